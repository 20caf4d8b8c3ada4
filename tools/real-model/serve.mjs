// A thin OpenAI-compatible chat-completions server on 127.0.0.1 over
// node-llama-cpp, for eaiw's end-to-end test with a real small model
// (tests/real_model.rs). One model, one context sequence, one request at a
// time (the others wait their turn).
//
//   node serve.mjs NODE_MODULES_DIR MODEL.gguf [THREADS]
//
// NODE_MODULES_DIR holds node-llama-cpp and its prebuilt
// @node-llama-cpp/linux-x64 (`.ci/run` installs them under target/real-model).
//
// Prints `{"port": N}` on stdout once the model is loaded. Speaks
// POST /v1/chat/completions with `messages`, `max_tokens` /
// `max_completion_tokens`, `temperature` (default 0: greedy), `seed`,
// `response_format` (`json_schema` becomes a grammar, `json_object` the JSON
// grammar) and `stream` (server-sent events, the usage chunk when
// `stream_options.include_usage`), and GET /stats: requests answered and
// the tokens and time they took. It is not a general server: no tools, no
// images, one choice.

import http from "node:http";
import { createRequire } from "node:module";
import path from "node:path";
import { pathToFileURL } from "node:url";

const [modulesDir, modelPath, threadsArg] = process.argv.slice(2);
if (!modulesDir || !modelPath) {
  console.error("usage: node serve.mjs NODE_MODULES_DIR MODEL.gguf [THREADS]");
  process.exit(2);
}
const threads = Number(threadsArg ?? 1);
const resolve = createRequire(path.join(path.resolve(modulesDir), "..", "package.json")).resolve;
const { getLlama, LlamaCompletion } = await import(pathToFileURL(resolve("node-llama-cpp")).href);

const llama = await getLlama({ gpu: false, build: "never", maxThreads: threads });
const model = await llama.loadModel({ modelPath });
const context = await model.createContext({ contextSize: 4096, threads });
const completion = new LlamaCompletion({ contextSequence: context.getSequence() });
const modelName = modelPath.split("/").pop();

const stats = { requests: 0, prompt_tokens: 0, completion_tokens: 0, prompt_ms: 0, generation_ms: 0 };
let queue = Promise.resolve();
let served = 0;

/** The prompt of a chat: Gemma's turn format over the messages. */
function promptOf(messages) {
  const turns = messages.map((m) => {
    const role = m.role === "assistant" ? "model" : "user";
    const text = typeof m.content === "string" ? m.content : JSON.stringify(m.content);
    return `<start_of_turn>${role}\n${text}<end_of_turn>\n`;
  });
  return turns.join("") + "<start_of_turn>model\n";
}

async function grammarOf(format) {
  if (!format) return undefined;
  if (format.type === "json_schema") return llama.createGrammarForJsonSchema(format.json_schema.schema);
  if (format.type === "json_object") return llama.getGrammarFor("json");
  return undefined;
}

/** Generates one reply, calling `onText` with each piece; resolves to its numbers. */
async function generate(body, onText) {
  const prompt = promptOf(body.messages ?? []);
  const promptTokens = model.tokenize(prompt).length;
  const grammar = await grammarOf(body.response_format);
  const started = performance.now();
  let firstAt = null;
  let completionTokens = 0;
  const result = await completion.generateCompletionWithMeta(prompt, {
    maxTokens: body.max_tokens ?? body.max_completion_tokens ?? 256,
    temperature: body.temperature ?? 0,
    seed: body.seed,
    grammar,
    onToken(tokens) {
      if (firstAt === null) firstAt = performance.now();
      completionTokens += tokens.length;
    },
    onTextChunk: onText,
  });
  const ended = performance.now();
  const promptMs = (firstAt ?? ended) - started;
  stats.requests += 1;
  stats.prompt_tokens += promptTokens;
  stats.completion_tokens += completionTokens;
  stats.prompt_ms += promptMs;
  stats.generation_ms += ended - (firstAt ?? ended);
  return {
    text: result.response,
    finish: result.metadata.stopReason === "maxTokens" ? "length" : "stop",
    usage: {
      prompt_tokens: promptTokens,
      completion_tokens: completionTokens,
      total_tokens: promptTokens + completionTokens,
    },
  };
}

function send(res, status, value) {
  const body = JSON.stringify(value);
  res.writeHead(status, { "content-type": "application/json", "content-length": Buffer.byteLength(body) });
  res.end(body);
}

async function chat(req, res, body) {
  served += 1;
  const head = { id: `chatcmpl-${served}`, created: Math.floor(Date.now() / 1000), model: modelName };
  if (!body.stream) {
    const r = await generate(body, () => {});
    send(res, 200, {
      ...head,
      object: "chat.completion",
      choices: [{ index: 0, message: { role: "assistant", content: r.text }, finish_reason: r.finish }],
      usage: r.usage,
    });
    return;
  }
  res.writeHead(200, { "content-type": "text/event-stream", "cache-control": "no-cache" });
  const event = (choices, extra = {}) =>
    res.write(`data: ${JSON.stringify({ ...head, object: "chat.completion.chunk", choices, ...extra })}\n\n`);
  event([{ index: 0, delta: { role: "assistant", content: "" }, finish_reason: null }]);
  const r = await generate(body, (text) => event([{ index: 0, delta: { content: text }, finish_reason: null }]));
  event([{ index: 0, delta: {}, finish_reason: r.finish }]);
  if (body.stream_options?.include_usage) event([], { usage: r.usage });
  res.end("data: [DONE]\n\n");
}

const server = http.createServer((req, res) => {
  if (req.method === "GET" && req.url === "/stats") return send(res, 200, stats);
  if (req.method !== "POST" || req.url.replace(/\/$/, "") !== "/v1/chat/completions") {
    return send(res, 404, { error: { message: "not found" } });
  }
  const parts = [];
  req.on("data", (c) => parts.push(c));
  req.on("end", () => {
    let body;
    try {
      body = JSON.parse(Buffer.concat(parts).toString("utf8"));
    } catch (e) {
      return send(res, 400, { error: { message: `the body is not JSON: ${e.message}` } });
    }
    queue = queue.then(() =>
      chat(req, res, body).catch((e) => {
        if (res.headersSent) res.destroy(e);
        else send(res, 500, { error: { message: String(e?.message ?? e) } });
      }),
    );
  });
});
server.listen(0, "127.0.0.1", () => {
  console.log(JSON.stringify({ port: server.address().port }));
});
