"""Check that the chapters write the book's quantities with one symbol each.

The book's notation is the table :data:`NOTATION`: one symbol per quantity,
the paper's where it has one, vectors bold as in the paper. ``book/notation.md``, an
appendix page, shows the table to the reader; ``tests/test_notation.py`` checks that it
names every symbol of :data:`NOTATION` and that no chapter's math uses one of the
*forbidden alternatives* listed beside each symbol.

What counts as a chapter's math: ``$...$`` and ``$$...$$`` in markdown cells (code
spans and fenced code removed first), and ``$...$`` inside the string literals of code
cells (the sentences of ``Markdown(f"...")``, plot labels and titles; an f-string's
replacement fields read as ``0``).

Matching is on LaTeX *atoms*, not on characters: an atom is a symbol (a letter, a Greek
letter, or the text of ``\\text{...}``/``\\mathrm{...}``), its decorations
(``\\mathbf``, ``\\bar``, ...) and its subscript and superscript. A forbidden
alternative is written as LaTeX for one atom; a subscript or superscript it omits must
be absent, ``*`` stands for any one that is present. ``D`` therefore matches the bare
letter D in math (``O(MD)``, ``D - H``) but not ``(M, D)`` in backticks, a word, or
``\\Delta``; ``e_*`` matches ``e_{ik}`` but neither ``e^{-n\\varepsilon^2/2}`` nor the
index of ``\\sigma_e``. Sub- and superscripts of a symbol are its indices and are not
searched; those of operators (``\\sum``, ``\\underbrace``, a parenthesis) are.

Run ``python tools/notation.py book/*.ipynb`` for the violations of the given
chapters, one line each (cell id and the offending math); exit status 1 if any.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Symbol:
    """One row of the notation table."""

    symbol: str  # LaTeX of the symbol, as the notation page's table writes it
    meaning: str
    code: str
    forbidden: tuple[str, ...] = field(default=())


# The book's notation. ``forbidden`` lists the alternative symbols for each quantity that
# the chapters must not use, as single LaTeX atoms (see the module docstring for the
# matching rules).
NOTATION: tuple[Symbol, ...] = (
    Symbol(
        r"M",
        "number of places in the map (landmarks, in the landmark chapter)",
        "`n_places`, rows of a reference set",
        (r"L",),
    ),
    Symbol(
        r"K",
        "number of reference sets (traverses, conditions); in general, the "
        r"number of vectors bundled ($K_s$ for dataset $s$)",
        "`n_sets`, `len(reference_sets)`",
        (r"N_s",),
    ),
    Symbol(r"Q", "number of query images", "rows of `queries`"),
    Symbol(r"n", "descriptor dimension", "`dim`, `D` in the shapes `(M, D)`", (r"D",)),
    Symbol(r"o", "dimension after a random projection", "`projected_dim`"),
    Symbol(
        r"\mathbf{G}",
        r"Gaussian random projection matrix, $o \times n$",
        "`hl.gaussian_projection(n, o)`",
    ),
    Symbol(
        r"\mathbf{r}_i^k",
        r"descriptor of place $i$ in reference set $k$ (vectors are "
        r"bold; $\mathbf{x}$, $\mathbf{y}$ are generic random vectors)",
        "`reference_sets[k][i]`",
        (r"x_{ik}", r"x_{jk}", r"r_*", r"r_*^*", r"\bar{r}_*"),
    ),
    Symbol(
        r"\mathbf{q}",
        r"a query descriptor ($\mathbf{q}_i$: of place $i$)",
        "a row of `queries`",
        (r"x_{iq}",),
    ),
    Symbol(
        r"\mathbf{r}_{\text{fused}, i}",
        r"HOPS signature of place $i$, "
        r"$\sum_k \mathbf{r}_i^k$; any bundle is an $\mathbf{r}_{\text{fused}}$ (of "
        r"dataset $s$: $\mathbf{r}_{\text{fused}, s}$)",
        "`hl.bundle(reference_sets)[i]`",
        (r"b", r"b_*", r"s_i", r"S", r"S_*", r"S_*^*", r"S^*", r"\mathbf{d}_s"),
    ),
    Symbol(
        r"\mathbf{S}",
        r"similarity matrix, $\mathbf{S}_{ij} = \cos(\mathbf{q}_i, "
        r"\mathbf{r}_j)$",
        "`hl.cosine_similarity(queries, refs)`",
    ),
    Symbol(
        r"\mathbf{p}_i",
        r"place signal: the part of place $i$'s descriptors that every "
        "condition shares",
        "`places` of `sample_descriptor_model`",
        (r"p_i", r"p_j", r"c_\ell"),
    ),
    Symbol(
        r"\mathbf{s}^k",
        r"condition shift, shared by every place of condition $k$ "
        r"(query condition: $\mathbf{s}^q$)",
        "`shifts`",
        (r"s_k", r"s_q", r"\bar{s}"),
    ),
    Symbol(
        r"\mathbf{e}_i^k",
        r"deviation of place $i$ under condition $k$, the rest of "
        r"$\mathbf{r}_i^k$ (the paper's noise vector **z**); of a descriptor from its dataset's "
        r"mean $\boldsymbol{\mu}_s$: $\mathbf{e}_j$",
        "the `sigma_noise` draw",
        (
            r"\mathbf{z}",
            r"\mathbf{z}_*",
            r"\mathbf{z}_*^*",
            r"z_j",
            r"z_q",
            r"e_*",
            r"e_*^*",
            r"\bar{e}_*",
            r"\boldsymbol{\xi}_*",
            r"n_*",
        ),
    ),
    Symbol(
        r"\sigma_p",
        r"scale of $\mathbf{p}_i$ (per-coordinate variance $\sigma_p^2/n$)",
        "`sigma_place`",
    ),
    Symbol(r"\sigma_s", r"scale of $\mathbf{s}^k$", "`sigma_shift`"),
    Symbol(
        r"\sigma_e", r"scale of $\mathbf{e}_i^k$ ($\sigma_{e,k}$: of set $k$)", "`sigma_noise`"
    ),
    Symbol(
        r"\sigma_d",
        r"scale of the query's deviation $\mathbf{d} = \mathbf{s}^q + "
        r"\mathbf{e}_i^q$ from its place",
        "`sigma_query`",
    ),
    Symbol(
        r"\rho",
        "share of a vector's energy (or of its deviation's) common to all the vectors bundled",
        "`rho`",
    ),
    Symbol(
        r"\mathrm{SNR}",
        r"signal-to-noise ratio of the own-place score, "
        r"$\mathrm{SNR}(K)$ against a $K$-set signature",
        "`theory.signature_snr`",
    ),
    Symbol(
        r"K^\ast",
        "bundle capacity: the number of members beyond which a member is no longer found",
        "`theory.bundle_capacity`",
    ),
    Symbol(
        r"d_{\text{eff}}",
        r"effective dimension (participation ratio "
        r"$(\sum_j \nu_j)^2 / \sum_j \nu_j^2$ of the covariance eigenvalues $\nu_j$)",
        "`d_eff`, `participation_ratio`",
        (r"d_{eff}",),
    ),
    Symbol(
        r"\tau",
        r"frame tolerance: a match $\hat\imath$ for a query of place $t$ is "
        r"correct when $\lvert \hat\imath - t\rvert \le \tau$",
        "`tolerance`",
    ),
    Symbol(
        r"\Delta",
        r"signed frame error of the top match, $\hat\imath - t$",
        "`hl.match_errors`",
        (r"e",),
    ),
    Symbol(
        r"\text{R@}N",
        r"Recall@$N$: share of the queries with a correct place among "
        r"their top $N$",
        "`hl.recall_at_n(..., n=N)`",
    ),
    Symbol(
        r"\varepsilon",
        "distortion allowed by a random projection; a threshold on a cosine",
        "`eps`",
    ),
    Symbol(r"\lambda", "forgetting factor of a running signature", "`decay`"),
)


def notation_table(notation=NOTATION) -> str:
    """The notation table as book/notation.md shows it (symbol | meaning | in the code)."""
    rows = ["| symbol | meaning | in the code |", "|---|---|---|"]
    rows += [f"| ${s.symbol}$ | {s.meaning} | {s.code} |" for s in notation]
    return "\n".join(rows)


# ---------------------------------------------------------------------------------------
# LaTeX atoms

_TOKEN = re.compile(r"\\[A-Za-z]+|\\.|[A-Za-z]|\d|\S")
_DECORATIONS = {
    r"\mathbf",
    r"\boldsymbol",
    r"\bm",
    r"\bar",
    r"\hat",
    r"\widehat",
    r"\tilde",
    r"\widetilde",
    r"\vec",
    r"\overline",
    r"\dot",
    r"\mathcal",
    r"\mathbb",
    r"\mathit",
    r"\mathsf",
}
# Commands whose argument is text or a name, read whole as one token.
_RAW = {
    r"\text",
    r"\mathrm",
    r"\operatorname",
    r"\textrm",
    r"\textbf",
    r"\textit",
    r"\texttt",
    r"\mbox",
    r"\begin",
    r"\end",
    r"\label",
    r"\tag",
    r"\color",
    r"\hspace",
    r"\vspace",
}
_TEXT_SYMBOLS = {r"\text", r"\mathrm", r"\operatorname", r"\textrm", r"\mbox"}
_GREEK = set(
    r"""\alpha \beta \gamma \delta \epsilon \varepsilon \zeta \eta \theta \vartheta
\iota \kappa \lambda \mu \nu \xi \pi \varpi \rho \varrho \sigma \varsigma \tau \upsilon \phi
\varphi \chi \psi \omega \Gamma \Delta \Theta \Lambda \Xi \Pi \Sigma \Upsilon \Phi \Psi
\Omega \ell \imath \jmath""".split()
)


@dataclass(frozen=True)
class Atom:
    """A symbol with its decorations (outermost first) and its scripts."""

    decor: tuple[str, ...]
    base: str
    sub: str | None = None
    sup: str | None = None

    def latex(self) -> str:
        s = self.base
        for d in reversed(self.decor):
            s = f"{d}{{{s}}}"
        if self.sub is not None:
            s += f"_{{{self.sub}}}"
        if self.sup is not None:
            s += f"^{{{self.sup}}}"
        return s


def _tokens(latex: str) -> list[str]:
    return _TOKEN.findall(latex)


def _join(tokens: list[str]) -> str:
    """A canonical string for a token list (scripts, raw arguments)."""
    out = ""
    for t in tokens:
        if re.search(r"\\[A-Za-z]+$", out) and t[:1].isalpha():
            out += " "
        out += t
    return out


class _Parser:
    def __init__(self, latex: str):
        self.t = _tokens(latex)
        self.i = 0
        self.atoms: list[Atom] = []

    def peek(self):
        return self.t[self.i] if self.i < len(self.t) else None

    def group_tokens(self) -> list[str]:
        """Consume ``{...}`` (the current token is ``{``) and return its inner tokens."""
        depth, start = 0, self.i
        while self.i < len(self.t):
            tok = self.t[self.i]
            self.i += 1
            if tok == "{":
                depth += 1
            elif tok == "}":
                depth -= 1
                if depth == 0:
                    return self.t[start + 1 : self.i - 1]
        return self.t[start + 1 :]  # unbalanced: the rest

    def argument_tokens(self) -> list[str]:
        """One argument: a braced group, or a single token."""
        if self.peek() == "{":
            return self.group_tokens()
        if self.peek() is None:
            return []
        self.i += 1
        return [self.t[self.i - 1]]

    def parse(self) -> list[Atom]:
        while self.i < len(self.t):
            self.item()
        return self.atoms

    def item(self):
        tok = self.peek()
        atom = None
        if tok == "{":
            self.atoms.extend(_parse_tokens(self.group_tokens()))
        elif tok in _RAW:
            self.i += 1
            raw = _join(self.argument_tokens())
            if tok in _TEXT_SYMBOLS:
                atom = Atom((), rf"\text{{{raw}}}")
        elif tok in _DECORATIONS:
            self.i += 1
            inner = _parse_tokens(self.decoration_argument())
            if len(inner) == 1 and inner[0].sub is None and inner[0].sup is None:
                atom = Atom((tok,) + inner[0].decor, inner[0].base)
            else:
                self.atoms.extend(inner)
        elif tok in ("_", "^"):
            # a script of an operator, a group or a parenthesis: searched like the text
            self.i += 1
            self.atoms.extend(_parse_tokens(self.argument_tokens()))
        else:
            self.i += 1
            if re.fullmatch(r"[A-Za-z]", tok) or tok in _GREEK:
                atom = Atom((), tok)
            elif re.fullmatch(r"\\[A-Za-z]+", tok):
                # an operator (\sum, \frac, \sqrt, ...): its scripts are searched
                return
        if atom is not None:
            self.atoms.append(self.scripts(atom))

    def decoration_argument(self) -> list[str]:
        if self.peek() == "{":
            return self.group_tokens()
        # \bar\mathbf r: a decoration of a decoration
        toks = []
        while self.peek() in _DECORATIONS:
            toks.append(self.t[self.i])
            self.i += 1
        toks += self.argument_tokens()
        return toks

    def scripts(self, atom: Atom) -> Atom:
        sub, sup = atom.sub, atom.sup
        while self.peek() in ("_", "^") or self.peek() == "'":
            tok = self.t[self.i]
            self.i += 1
            if tok == "'":
                sup = (sup or "") + "'"
                continue
            arg = self.argument_tokens()
            if arg and arg[0] in _RAW | _DECORATIONS and len(arg) == 1 and self.peek() == "{":
                arg = arg + ["{"] + self.group_tokens() + ["}"]
            text = _join(arg)
            if tok == "_":
                sub = text
            else:
                sup = text
        return Atom(atom.decor, atom.base, sub, sup)


def _parse_tokens(tokens: list[str]) -> list[Atom]:
    p = _Parser("")
    p.t = list(tokens)
    return p.parse()


def atoms(latex: str) -> list[Atom]:
    """The symbol atoms of a LaTeX math string, in order."""
    return _Parser(latex).parse()


def pattern(latex: str) -> Atom:
    """Parse one forbidden alternative; it must be exactly one atom."""
    found = atoms(latex)
    if len(found) != 1:
        raise ValueError(
            f"a notation pattern must be one LaTeX symbol; {latex!r} has {len(found)}"
        )
    return found[0]


def _script_matches(pat: str | None, got: str | None) -> bool:
    if pat is None:
        return got is None
    if pat == "*":
        return got is not None
    return pat == got


def matches(pat: Atom, atom: Atom) -> bool:
    return (
        pat.decor == atom.decor
        and pat.base == atom.base
        and _script_matches(pat.sub, atom.sub)
        and _script_matches(pat.sup, atom.sup)
    )


def forbidden_patterns(notation=NOTATION) -> list[tuple[Atom, str, Symbol]]:
    """``(pattern atom, pattern text, the symbol to use instead)`` for every alternative."""
    return [(pattern(f), f, s) for s in notation for f in s.forbidden]


def violations_in_math(latex: str, notation=NOTATION) -> list[tuple[str, str]]:
    """``(forbidden alternative, symbol to use)`` for every forbidden atom of ``latex``."""
    pats = forbidden_patterns(notation)
    out = []
    for atom in atoms(latex):
        for pat, text, sym in pats:
            if matches(pat, atom):
                out.append((text, sym.symbol))
    return out


# ---------------------------------------------------------------------------------------
# The math of a chapter

_FENCE = re.compile(r"^(```|~~~).*?^\1[ \t]*$", re.S | re.M)
_CODE_SPAN = re.compile(r"(`+)(?!`).+?(?<!`)\1(?!`)", re.S)
_DISPLAY = re.compile(r"\$\$(.+?)\$\$", re.S)
_INLINE = re.compile(r"(?<![\\$])\$(?!\$)((?:\\.|[^$\\\n]|\n(?!\s*\n))+?)\$")


def markdown_math(text: str) -> list[str]:
    """The ``$$...$$`` and ``$...$`` math of a markdown text, code removed."""
    text = _FENCE.sub("", text)
    text = _CODE_SPAN.sub("", text)
    found = [m.group(1) for m in _DISPLAY.finditer(text)]
    text = _DISPLAY.sub(" ", text)
    return found + [m.group(1) for m in _INLINE.finditer(text)]


def _string_value(node) -> str | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.JoinedStr):
        parts = []
        for v in node.values:
            if isinstance(v, ast.Constant):
                parts.append(str(v.value))
            else:
                parts.append("0")  # a replacement field: a number, most of the time
        return "".join(parts)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        left, right = _string_value(node.left), _string_value(node.right)
        if left is not None and right is not None:
            return left + right
    return None


def code_strings(source: str) -> list[str]:
    """The string literals of a code cell (maximal: concatenations taken whole)."""
    lines = [
        ("#" + line) if line.lstrip().startswith(("%", "!")) else line
        for line in source.splitlines()
    ]
    try:
        tree = ast.parse("\n".join(lines))
    except SyntaxError:
        return []
    out: list[str] = []

    def visit(node):
        value = _string_value(node)
        if value is not None:
            out.append(value)
            return
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return out


def code_math(source: str) -> list[str]:
    return [m.group(1) for s in code_strings(source) for m in _INLINE.finditer(s)]


def chapter_math(path: Path) -> list[tuple[str, str]]:
    """``(cell id, math)`` for every piece of math of a notebook."""
    nb = json.loads(Path(path).read_text(encoding="utf-8"))
    out = []
    for i, cell in enumerate(nb["cells"]):
        src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        cid = cell.get("id", f"#{i}")
        if cell["cell_type"] == "markdown":
            out += [(cid, m) for m in markdown_math(src)]
        elif cell["cell_type"] == "code":
            out += [(cid, m) for m in code_math(src)]
    return out


def chapter_violations(path: Path, notation=NOTATION) -> list[tuple[str, str, str, str]]:
    """``(cell id, math, forbidden alternative, symbol to use)`` of a notebook."""
    return [
        (cid, math, bad, use)
        for cid, math in chapter_math(path)
        for bad, use in violations_in_math(math, notation)
    ]


def notation_page_symbols(page: Path = ROOT / "book" / "notation.md") -> list[Atom]:
    """The atoms of the first column of the table under the page's ``# Notation`` title
    (or a ``## Notation`` section), up to the next section."""
    text = Path(page).read_text(encoding="utf-8")
    m = re.search(r"^#{1,2} Notation\s*$(.*?)(?=^#{1,2} |\Z)", text, re.S | re.M)
    if m is None:
        raise ValueError(f"{page} has no 'Notation' title or section")
    found = []
    for line in m.group(1).splitlines():
        if line.startswith("|") and not re.match(r"^\|[-| :]+\|$", line.strip()):
            first = line.strip().strip("|").split("|")[0]
            for math in markdown_math(first):
                found += atoms(math)
    return found


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("notebooks", nargs="+", type=Path)
    args = ap.parse_args(argv)
    bad = 0
    for nb in args.notebooks:
        for cid, math, alt, use in chapter_violations(nb):
            bad += 1
            flat = " ".join(math.split())[:90]
            print(f"{nb}: cell {cid}: {alt} in ${flat}$ -> use {use}")
    if bad:
        print(f"{bad} notation violation(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
