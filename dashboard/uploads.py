"""Uploads that cannot hurt the server: size caps before the bytes are held, parsing off the event loop.

`BoundedDropper` is a drop zone that sends a file in chunks, with the size cap enforced on the server too: the
browser's check stops honest users before anything is sent, and a client that skips it is cut off as
soon as its chunks pass the cap (the chunks received are dropped at once, so the memory goes back). Chunks are
small (`CHUNK_BYTES`), so no single websocket message comes near `panel serve --websocket-max-message-size`.

`off_loop` parses an upload in a worker thread with a time limit and hands the result back on the session's
event loop, so one user's upload never holds up another user's page.

`UploadTask` is an upload's progress and Cancel on the page: the chunks as they arrive (`BoundedDropper`'s
`on_chunk`), then the read in a worker thread, then the result applied. Cancel at any stage drops what was
received and ignores the read's result when it comes (a reader cannot be stopped mid-file, but its own bounds
end it within seconds), so the previous trajectory / case stays as it was.
"""
from __future__ import annotations

import logging
import threading
import time

import panel as pn
import param
from panel.custom import JSComponent

log = logging.getLogger(__name__)

CHUNK_BYTES = 500_000  # bytes per websocket message of an upload
PARSE_SECONDS = 20.0  # an upload not parsed by then is refused (the readers' own bounds make this rare)


# The browser side of `BoundedDropper`: a drop zone over a plain file input. The size is checked before a byte
# is read; the file goes in CHUNK_BYTES slices, each one websocket message (`model.send_msg`, an ArrayBuffer
# arrives as bytes). Nothing waits on an animation: FilePond (Panel's FileDropper) holds an upload until its
# list animation rests, 1.2 s after the file is given (filepond src/js/app/index.js, `processDispatchQueue`
# only when resting; pqina/filepond #753, #1030), which was most of a survey upload's 3.3-3.9 s.
_DROPPER_ESM = """
export function render({ model, el }) {
  const box = document.createElement("label");
  box.className = "detf-drop";
  const input = document.createElement("input");
  input.type = "file";
  input.className = "detf-drop-input";
  if (model.accept) input.accept = model.accept;
  const text = document.createElement("span");
  text.className = "detf-drop-text";
  const idle = () => { text.textContent = model.label || "Drop a file here or click to browse"; };
  idle();
  box.append(input, text);
  const mb = (n) => (n < 1048576 ? (n / 1024).toFixed(0) + " kB" : (n / 1048576).toFixed(1) + " MB");
  let current = 0;  // a newer file given while one is being sent stops the older one
  async function send(file) {
    if (!file) return;
    const mine = ++current;
    if (file.size > model.max_bytes) {
      text.textContent = file.name + ": " + mb(file.size) + ", over the " + mb(model.max_bytes) + " limit: not sent";
      model.send_msg({ refused: file.name, size: file.size });
      input.value = "";
      return;
    }
    const size = model.chunk_bytes;
    const total = Math.max(1, Math.ceil(file.size / size));
    for (let i = 0; i < total; i++) {
      if (mine !== current) return;
      const data = await file.slice(i * size, Math.min(file.size, (i + 1) * size)).arrayBuffer();
      model.send_msg({ name: file.name, chunk: i + 1, total_chunks: total, data: data });
      text.textContent = file.name + ": sent " + (i + 1) + " of " + total;
    }
    text.textContent = file.name + " (" + mb(file.size) + "): sent. Drop or click for another file.";
    input.value = "";  // the same file can be given again
  }
  input.addEventListener("change", () => send(input.files[0]));
  box.addEventListener("dragover", (e) => { e.preventDefault(); box.classList.add("detf-drop-over"); });
  box.addEventListener("dragleave", () => box.classList.remove("detf-drop-over"));
  box.addEventListener("drop", (e) => {
    e.preventDefault();
    box.classList.remove("detf-drop-over");
    send(e.dataTransfer.files[0]);
  });
  model.on("label", idle);
  return box;
}
"""

_DROPPER_CSS = """
.detf-drop { display: flex; align-items: center; justify-content: center; box-sizing: border-box;
  width: 100%; height: 100%; min-height: 44px; padding: 6px 12px; border: 2px dashed #9aa5b1; border-radius: 6px;
  background: #f4f6f8; color: #37474f; cursor: pointer; text-align: center; font-size: 0.95em; }
.detf-drop:hover, .detf-drop-over { border-color: #1565c0; background: #e3f2fd; }
.detf-drop-input { position: absolute; width: 1px; height: 1px; opacity: 0; overflow: hidden; }
"""


class BoundedDropper(JSComponent):
    """A file drop zone that refuses (server side too) a file larger than `max_bytes`, calling
    `on_refused(name, size)` on the event loop, and keeps nothing of it. `value` is {file name: bytes} of the
    files received, a new dict at each file (the views read the names whose bytes are new)."""

    value = param.Dict(default={}, doc="The files received: name -> bytes.")
    label = param.String(default="", doc="What the zone says when idle.")
    accept = param.String(default="", doc="The file input's accept attribute ('' = any file).")
    max_bytes = param.Integer(default=2**20, doc="The size limit, bytes.")
    chunk_bytes = param.Integer(default=CHUNK_BYTES, doc="Bytes per websocket message.")

    _esm = _DROPPER_ESM
    _stylesheets = [_DROPPER_CSS]

    def __init__(self, max_bytes: int, on_refused=None, on_chunk=None, **params):
        super().__init__(max_bytes=max_bytes, **params)
        self.on_refused = on_refused
        self.on_chunk = on_chunk  # on_chunk(name, chunk, total_chunks) as each chunk arrives (progress)
        self._file_buffer: dict[str, list[bytes]] = {}
        self._refused: set[str] = set()

    def _handle_msg(self, msg) -> None:
        if not isinstance(msg, dict):
            return
        if "refused" in msg:  # the browser's own check: nothing was sent
            if self.on_refused is not None:
                self.on_refused(str(msg["refused"]), int(msg.get("size") or 0))
            return
        self.receive(msg)

    def receive(self, data: dict) -> None:
        """One chunk {name, chunk (1-based), total_chunks, data}: kept while under the cap, else the file's
        chunks are dropped at once and `on_refused` is called; the last chunk makes the file a `value`."""
        name = str(data.get("name", ""))
        chunk, total = int(data.get("chunk") or 1), int(data.get("total_chunks") or 1)
        part = data.get("data") or b""
        if chunk == 1:  # one file at a time: a new file drops any other's unfinished chunks
            self._file_buffer = {name: []}
            self._refused.discard(name)
        if name in self._refused or name not in self._file_buffer:
            return
        size = sum(len(b) for b in self._file_buffer[name]) + len(part)
        if size > self.max_bytes or total * self.chunk_bytes > self.max_bytes + self.chunk_bytes:
            self._file_buffer.pop(name, None)  # what was received is dropped now, not at the end
            self._refused.add(name)
            if self.on_refused is not None:
                self.on_refused(name, max(size, total * self.chunk_bytes))
            return
        self._file_buffer[name].append(bytes(part))
        if self.on_chunk is not None:
            self.on_chunk(name, chunk, total)
        if chunk >= total:
            files = {**self.value, name: b"".join(self._file_buffer.pop(name))}
            if files == self.value:
                self.param.trigger("value")  # the same file given again is read again
            else:
                self.value = files

    def drop(self, name: str) -> None:
        """Forget the file `name` now (Cancel): what was received goes, and its further chunks are ignored."""
        self._file_buffer.pop(name, None)
        self._refused.add(name)


def off_loop(work, on_result, on_error, timeout: float = PARSE_SECONDS, blocking: bool | None = None) -> None:
    """Run `work()` in a thread; then `on_result(value)` or `on_error(exception)` on the session's event loop.

    Without a server (tests, notebooks) it runs here and now (`blocking=False`: in a thread all the same, the
    answer given from that thread, as the Runner does without a server). A `work` still running after
    `timeout` s is reported as an error (TimeoutError) and its late result is ignored.
    """
    doc = pn.state.curdoc
    served = doc is not None and getattr(doc, "session_context", None) is not None
    if blocking is None:
        blocking = not served
    if blocking:
        try:
            value = work()
        except Exception as exc:  # the caller decides what to show
            on_error(exc)
            return
        on_result(value)
        return
    from panel.io.state import set_curdoc

    done = threading.Event()
    lock = threading.Lock()

    def post(fn):
        with lock:
            if done.is_set():
                return  # already answered (the other of result / timeout came first)
            done.set()
        if not served:
            fn()
            return
        with set_curdoc(doc):
            pn.state.execute(fn, schedule=True)

    def run():
        try:
            value = work()
        except Exception as exc:
            post(lambda err=exc: on_error(err))  # bound now: `exc` is unset after the except block
            return
        post(lambda: on_result(value))

    threading.Thread(target=run, daemon=True, name="detf-upload").start()
    timer = threading.Timer(timeout, lambda: post(lambda: on_error(TimeoutError(
        f"reading the file took longer than {timeout:g} s"))))
    timer.daemon = True
    timer.start()


def refusal_reason(exc: Exception) -> str:
    """Why an upload was not read, for the user: the reader's own message for a refusal or a time-out, else
    only the kind of failure (an unexpected error's text is not for the page)."""
    from engine.errors import InputError

    return str(exc) if isinstance(exc, (InputError, TimeoutError)) else f"unreadable ({type(exc).__name__})"



class UploadTask(param.Parameterized):
    """One upload box's progress and Cancel: receiving (by chunks), reading (in a worker thread), applying.

        task = UploadTask("Survey")
        dropper = BoundedDropper(..., on_chunk=task.receiving)
        task.read(name, work, on_result, on_error)   # work() off the loop; on_result(value) on it
        task.cancel()                                # nothing of the upload is applied; `on_cancel(name)`

    `progress` (0-100) and `status` are shown by `runs.status.progress_line`; the first 60 % is the chunks
    received, the read then holds at 60-90 % (a reader reports no progress of its own), 100 % when applied.
    """

    running = param.Boolean(default=False, doc="An upload is being received or read.")
    progress = param.Integer(default=0, bounds=(0, 100), doc="Progress of the upload, percent.")
    status = param.String(default="", doc="What the upload is doing, for the user.")

    RECEIVED = 60  # percent of the bar when every chunk has arrived

    def __init__(self, what: str, on_cancel=None, **params):
        super().__init__(**params)
        self.what = what  # "Survey", "Case": the message's first word
        self.on_cancel = on_cancel  # on_cancel(name): the view drops its dropper's state, says so
        self.file = ""
        self._ticket = 0  # which read is current: a cancelled read's late answer carries an older ticket
        self._started = 0.0

    def receiving(self, name: str, chunk: int, total: int) -> None:
        """A chunk of `name` arrived (on the event loop)."""
        if chunk <= 1:
            self._ticket += 1
            self.file, self._started = name, time.monotonic()
        if not self.running or self.file != name:
            self.file = name
            self.running = True
        self.param.update(progress=int(self.RECEIVED * chunk / max(total, 1)),
                          status=f"{self.what} {name!r}: received {chunk} of {total} part{'s' if total > 1 else ''}…")

    def read(self, name: str, work, on_result, on_error, blocking: bool | None = None) -> None:
        """Read the upload off the event loop (`off_loop`); `on_result` / `on_error` run unless cancelled."""
        if self.file != name or not self.running:
            self._ticket += 1
            self.file, self._started = name, time.monotonic()
        ticket = self._ticket
        self.param.update(running=True, progress=self.RECEIVED, status=f"{self.what} {name!r}: reading…")

        def answer(fn, read: bool):
            def apply(value):
                if ticket != self._ticket:
                    return  # cancelled (or another upload started): nothing of this one is applied
                self.param.update(progress=90, status=f"{self.what} {name!r}: applying…")
                try:
                    fn(value)
                finally:
                    took = f"{time.monotonic() - self._started:.1f} s"
                    self._done(ticket, f"{self.what} {name!r}: " + (f"read in {took}." if read else
                                                                     "not read (see the message above)."))
            return apply
        off_loop(work, answer(on_result, True), answer(on_error, False), blocking=blocking)

    def _done(self, ticket: int, text: str) -> None:
        if ticket == self._ticket:
            self.param.update(running=False, progress=100, status=text)

    def cancel(self) -> None:
        """Stop the upload: its chunks are dropped, a read's answer is ignored, the previous state stays."""
        if not self.running:
            return
        self._ticket += 1
        name = self.file
        self.param.update(running=False, progress=0, status=f"{self.what} {name!r}: cancelled, nothing changed.")
        if self.on_cancel is not None:
            self.on_cancel(name)

    def panel(self, **params):
        """The bar with the status, and the Cancel button (enabled while the upload goes on)."""
        from dashboard.runs.status import progress_line

        button = pn.widgets.Button(label="Cancel upload", color="warning", width=130,
                                   disabled=self.param.running.rx.not_(),
                                   css_classes=[f"detf-cancel-upload-{self.what.lower()}"])
        button.on_click(lambda e: self.cancel())
        line = progress_line(self, sizing_mode="stretch_width", margin=(0, 10),
                             css_classes=[f"detf-upload-status-{self.what.lower()}"])
        params.setdefault("margin", (12, 0, 4, 0))  # clear of the dropper's box, which is taller than its height
        return pn.Row(line, button, sizing_mode="stretch_width", **params)
