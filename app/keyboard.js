// Keyboard shortcuts of the Annotate view. Loaded once into the page <head>; it only clicks, focuses and sets
// the Gradio components found by their elem_id ("mx-…"), so the server sees ordinary user input.
// No shortcut fires while a text box has focus: Escape leaves the text box first.
// Helpers shared by both views' shortcuts (defined once per page).
window.mactionDom = window.mactionDom || (() => {
  const NOT_TEXT = ["radio", "checkbox", "button", "submit", "reset", "range", "color", "file", "image"];
  const byId = (id) => document.getElementById(id);
  const shown = (el) => !!el && el.getClientRects().length > 0;
  function isTextEntry(el) {
    if (!el || !el.tagName) return false;
    if (el.isContentEditable || el.tagName === "TEXTAREA" || el.tagName === "SELECT") return true;
    return el.tagName === "INPUT" && !NOT_TEXT.includes((el.type || "text").toLowerCase());
  }
  function click(id) {
    const el = byId(id);
    if (shown(el) && !el.disabled) el.click();
  }
  function focusText(id) {
    const el = document.querySelector(`#${id} textarea, #${id} input`);
    if (!el) return;
    el.focus();
    el.scrollIntoView({ block: "nearest" });
  }
  return { byId, shown, isTextEntry, click, focusText };
})();

(() => {
  if (window.__mactionKeys) return;
  window.__mactionKeys = true;

  const ROWS = ["mx-j-0", "mx-j-1", "mx-j-2", "mx-j-3", "mx-j-4", "mx-j-5",
    "mx-env", "mx-crowd", "mx-obstacles", "mx-routes", "mx-peds"];
  const ACTION_ROWS = 6;
  const JUDGEMENTS = { e: "excluded", u: "uncomfortable", c: "comfortable" };
  const TEXT = { d: "mx-desc", m: "mx-motion", o: "mx-comment", k: "mx-skip-reason" };
  let row = 0;
  let shownItem = null;

  const { byId, shown, isTextEntry, click, focusText } = window.mactionDom;

  function markRow() {
    ROWS.forEach((id, index) => {
      const el = byId(id);
      if (!el) return;
      if (index === row) el.setAttribute("data-mx-active", "");
      else el.removeAttribute("data-mx-active");
    });
    const active = byId(ROWS[row]);
    if (active) active.scrollIntoView({ block: "nearest" });
  }

  // Gradio's own state of a choice is in aria-checked (the DOM "checked" flag can lag behind it).
  const isOn = (input) => (input.hasAttribute("aria-checked")
    ? input.getAttribute("aria-checked") === "true" : input.checked);

  function choose(id, value) {
    const input = document.querySelector(`#${id} input[type=radio][value="${value}"]`);
    if (input && !isOn(input)) input.click();
  }

  function cycleRadio(id, delta) {
    const inputs = Array.from(document.querySelectorAll(`#${id} input[type=radio]`));
    if (!inputs.length) return;
    const current = inputs.findIndex(isOn);
    const next = current < 0 ? (delta > 0 ? 0 : inputs.length - 1)
      : Math.max(0, Math.min(inputs.length - 1, current + delta));
    if (next !== current) inputs[next].click();
  }

  function bumpNumber(id, delta) {
    const input = document.querySelector(`#${id} input[type=number]`);
    if (!input) return;
    const min = input.min === "" ? -Infinity : Number(input.min);
    const current = input.value === "" ? (delta > 0 ? min - 1 : min) : Number(input.value);
    const next = Math.max(min === -Infinity ? 0 : min, current + delta);
    const setter = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value").set;
    setter.call(input, String(next));
    input.dispatchEvent(new Event("input", { bubbles: true }));
    input.dispatchEvent(new Event("change", { bubbles: true }));
  }

  function toggleTie(id) {
    const other = Array.from(document.querySelectorAll(`#${id} input[type=radio]`)).find((i) => !isOn(i));
    if (other) other.click();
  }

  function toggleBox(id) {
    const box = document.querySelector(`#${id} input[type=checkbox]`);
    if (box) box.click();
  }

  function openOverride() {
    const box = byId("mx-override-box");
    const content = box && box.querySelector("[data-testid=accordion-content]");
    if (content && content.style.display === "none") box.querySelector(".label-wrap")?.click();
    setTimeout(() => {
      const toggle = document.querySelector("#mx-override input[type=checkbox]");
      if (toggle && !isOn(toggle)) toggle.click();
      focusText("mx-ranked");
    }, 50);
  }

  function change(delta) {
    const id = ROWS[row];
    if (document.querySelector(`#${id} input[type=number]`)) bumpNumber(id, delta);
    else cycleRadio(id, delta);
  }

  document.addEventListener("keydown", (ev) => {
    if (ev.defaultPrevented || ev.isComposing) return;
    const target = ev.target;
    if (isTextEntry(target)) {
      if (ev.key === "Escape") {
        target.blur();
        ev.preventDefault();
      }
      return;
    }
    if (!shown(byId("mx-work")) || ev.altKey || ev.metaKey) return;
    if (ev.ctrlKey) {
      if (ev.key === "Enter") {
        click("mx-submit");
        ev.preventDefault();
      }
      return;
    }
    const key = ev.key.length === 1 ? ev.key.toLowerCase() : ev.key;
    if (key >= "1" && key <= "6") row = Number(key) - 1;
    else if (key === "ArrowDown") row = Math.min(ROWS.length - 1, row + 1);
    else if (key === "ArrowUp") row = Math.max(0, row - 1);
    else if (key === "ArrowRight") change(1);
    else if (key === "ArrowLeft") change(-1);
    else if (key in JUDGEMENTS) {
      if (row >= ACTION_ROWS) return;
      choose(ROWS[row], JUDGEMENTS[key]);
      row = Math.min(ROWS.length - 1, row + 1);
    } else if (key in TEXT) focusText(TEXT[key]);
    else if (key === "f") toggleTie("mx-forward");
    else if (key === "t") toggleTie("mx-turn");
    else if (key === "s") toggleBox("mx-unsure");
    else if (key === "g") document.querySelector("#mx-guidelines .label-wrap")?.click();
    else if (key === "b") click("mx-back");
    else if (key === "n") click("mx-resume");
    else if (key === "v") openOverride();
    else return;
    ev.preventDefault();
    markRow();
  }, true);

  // A new item: start again at the first action row, at the top of the page.
  new MutationObserver(() => {
    const item = document.querySelector("#mx-item [data-item]");
    const current = item ? item.getAttribute("data-item") : null;
    if (current === shownItem) return;
    shownItem = current;
    row = 0;
    if (document.activeElement && document.activeElement !== document.body) document.activeElement.blur();
    markRow();
    window.scrollTo({ top: 0 });
  }).observe(document.documentElement, { childList: true, subtree: true });
})();

// Keyboard shortcuts of the Adjudicate view (same rules: clicks and focus only, never while a text box has focus;
// Escape, handled above, leaves a text box). They act only while the Adjudicate view's work area is on screen.
(() => {
  if (window.__mactionAdjudicateKeys) return;
  window.__mactionAdjudicateKeys = true;

  const BUTTONS = {
    a: "mx-adj-accept-a", b: "mx-adj-accept-b", s: "mx-adj-accept-s",
    j: "mx-adj-next", n: "mx-adj-next", k: "mx-adj-prev", p: "mx-adj-prev",
  };
  const TEXT = { e: "mx-adj-ranking", r: "mx-adj-reason", d: "mx-adj-desc", m: "mx-adj-motion" };
  let shownKey = null;

  const { byId, shown, isTextEntry, click, focusText } = window.mactionDom;

  document.addEventListener("keydown", (ev) => {
    if (ev.defaultPrevented || ev.isComposing || isTextEntry(ev.target)) return;
    if (!shown(byId("mx-adj-work")) || ev.altKey || ev.metaKey) return;
    if (ev.ctrlKey) {
      if (ev.key === "Enter") {
        click("mx-adj-save");
        ev.preventDefault();
      }
      return;
    }
    const key = ev.key.length === 1 ? ev.key.toLowerCase() : ev.key;
    if (key in BUTTONS) click(BUTTONS[key]);
    else if (key in TEXT) focusText(TEXT[key]);
    else if (key === "g") document.querySelector("#mx-adj-guidelines .label-wrap")?.click();
    else return;
    ev.preventDefault();
  }, true);

  // A new case: leave any text box, back to the top. A live preview that answers for an earlier case is hidden.
  new MutationObserver(() => {
    const item = document.querySelector("#mx-adj-item [data-key]");
    const key = item ? item.getAttribute("data-key") : null;
    const preview = byId("mx-adj-preview");
    const fragment = preview && preview.querySelector("[data-for]");
    if (fragment && key !== null && fragment.getAttribute("data-for") !== key) preview.setAttribute("data-stale", "");
    else if (preview) preview.removeAttribute("data-stale");
    if (key === shownKey) return;
    shownKey = key;
    if (key === null) return;
    const active = document.activeElement;
    if (active && active !== document.body && byId("mx-adj-work")?.contains(active)) active.blur();
    window.scrollTo({ top: 0 });
  }).observe(document.documentElement, { childList: true, subtree: true, characterData: true, attributes: true,
    attributeFilter: ["data-key", "data-for"] });
})();
