// Autosave of the Annotate view. Every edit schedules a save (text after a short pause, choices at once); at most
// one save is in flight, and the hidden #mx-autosave button is clicked only when the page is settled, so the
// values and the item they belong to are always sent together. Submit, skip, back and "return" wait for the
// last save's answer, so no late answer ever lands on the next item. The server's reply names its item
// (data-for); a reply about another item is hidden rather than shown.
(() => {
  if (window.__mactionAutosave) return;
  window.__mactionAutosave = true;

  const TEXT_DELAY = 400;
  const CHOICE_DELAY = 40;
  const LOST_AFTER = 8000;
  const LEAVE_BUTTONS = ["mx-submit", "mx-skip", "mx-back", "mx-resume"];
  let timer = null;
  let inFlight = 0; // time the current save was sent (0: none)
  let pending = false; // an edit arrived while a save was in flight
  let held = null; // a leave button click waiting for the last save's answer
  let releasing = false;
  let lastReply = null;

  const byId = (id) => document.getElementById(id);

  function dirty(on) {
    const save = byId("mx-save");
    if (!save) return;
    if (on) save.setAttribute("data-dirty", "");
    else save.removeAttribute("data-dirty");
  }

  function busy() {
    if (inFlight && Date.now() - inFlight > LOST_AFTER) inFlight = 0; // the answer was lost: do not hang
    return inFlight !== 0;
  }

  function fire() {
    timer = null;
    if (busy()) {
      pending = true;
      return;
    }
    const button = byId("mx-autosave");
    if (!button) return;
    pending = false;
    inFlight = Date.now();
    button.click();
  }

  function schedule(delay) {
    dirty(true);
    if (timer) clearTimeout(timer);
    timer = setTimeout(fire, delay);
  }

  function flush() {
    if (timer) {
      clearTimeout(timer);
      fire();
    }
  }

  function settled() {
    return !timer && !busy() && !pending;
  }

  function release() {
    const button = held;
    held = null;
    if (!button) return;
    releasing = true;
    button.click();
    releasing = false;
  }

  function onReply() {
    inFlight = 0;
    if (pending) {
      fire();
      return;
    }
    if (settled()) {
      if (!timer) dirty(false);
      release();
    }
  }

  // Edits in the form (not the skip reason, which is not part of the annotation).
  document.addEventListener("input", (ev) => {
    const form = byId("mx-work");
    if (!form || !form.contains(ev.target) || byId("mx-skip-reason")?.contains(ev.target)) return;
    const t = ev.target;
    const typing = t.tagName === "TEXTAREA" || (t.tagName === "INPUT" && (t.type === "text" || t.type === "number"));
    schedule(typing ? TEXT_DELAY : CHOICE_DELAY);
  }, true);

  // Leaving an item waits for the last save.
  document.addEventListener("click", (ev) => {
    if (releasing) return;
    const button = LEAVE_BUTTONS.map(byId).find((b) => b && b.contains(ev.target));
    if (!button) return;
    flush();
    if (settled()) return;
    held = button;
    ev.preventDefault();
    ev.stopImmediatePropagation();
  }, true);

  document.addEventListener("keydown", (ev) => {
    const reason = byId("mx-skip-reason");
    if (ev.key !== "Enter" || !reason || !reason.contains(ev.target)) return;
    flush();
    if (settled()) return;
    held = byId("mx-skip");
    ev.preventDefault();
    ev.stopImmediatePropagation();
  }, true);

  window.addEventListener("pagehide", flush);
  setInterval(() => {  // recover when an answer never came (e.g. the connection dropped)
    if (!busy() && !timer) {
      if (pending) fire();
      else if (held) release();
    }
  }, 1000);

  function hideStale(id, key) {
    const box = byId(id);
    const fragment = box && box.querySelector("[data-for]");
    if (!fragment) return;
    if (key !== null && fragment.getAttribute("data-for") !== key) box.setAttribute("data-stale", "");
    else box.removeAttribute("data-stale");
  }

  new MutationObserver(() => {
    const item = document.querySelector("#mx-item [data-key]");
    const key = item ? item.getAttribute("data-key") : null;
    hideStale("mx-save", key);
    hideStale("mx-ranking", key);
    const answer = document.querySelector('#mx-save [data-reply="autosave"]');
    const stamp = answer ? answer.getAttribute("data-n") : null;
    if (stamp && stamp !== lastReply) {
      lastReply = stamp;
      onReply();
    }
  }).observe(document.documentElement, { childList: true, subtree: true, characterData: true, attributes: true,
    attributeFilter: ["data-n", "data-key"] });
})();
