// A promise per request over the worker's message protocol (see worker.js). Requests are answered in order;
// progress messages (evaluation rows) go to the request's onProgress callback.

const PROGRESS = new Set(['eval-row']);

export class WorkerClient {
  constructor(url) {
    this.pending = new Map();
    this.nextId = 1;
    this.broken = null;
    this.onCrash = null;
    this.worker = new Worker(url, { type: 'module' });
    this.worker.onmessage = (event) => this.receive(event.data);
    // A module that fails to load (e.g. pkg/ not built) or a crash: fail every request with a message.
    this.worker.onerror = (event) => {
      event.preventDefault?.();
      this.fail(event.message || 'the worker failed to start (is pkg/ built?)');
    };
    this.worker.onmessageerror = () => this.fail('a message from the worker could not be read');
  }

  call(message, transfer = [], onProgress = null) {
    if (this.broken) return Promise.reject(new Error(this.broken));
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject, onProgress });
      this.worker.postMessage({ ...message, id }, transfer);
    });
  }

  receive(msg) {
    const p = this.pending.get(msg.id);
    if (!p) return;
    if (PROGRESS.has(msg.type)) {
      p.onProgress?.(msg);
      return;
    }
    this.pending.delete(msg.id);
    if (msg.type === 'error') p.reject(Object.assign(new Error(msg.message), { code: msg.code }));
    else p.resolve(msg);
  }

  fail(message) {
    this.broken = message;
    for (const p of this.pending.values()) p.reject(new Error(message));
    this.pending.clear();
    this.onCrash?.(message);
  }
}
