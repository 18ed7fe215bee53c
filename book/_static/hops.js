/* The book's own script (loaded by html_js_files in _config.yml).
   A table's caption is drawn above its scrolling box instead of inside it: a table wider
   than the column scrolls sideways, and its caption stays whole, wrapped to the column. */
document.addEventListener("DOMContentLoaded", function () {
  document.querySelectorAll("table > caption").forEach(function (caption) {
    var table = caption.parentElement;
    var box = table.closest(".pst-scrollable-table-container") || table;
    var moved = document.createElement("div");
    moved.className = "table-caption";
    moved.id = (table.id || "table") + "-caption";
    moved.innerHTML = caption.innerHTML;
    box.parentNode.insertBefore(moved, box);
    table.setAttribute("aria-labelledby", moved.id);
    caption.remove();
  });
});
