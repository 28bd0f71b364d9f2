//! `[llm]`: the LLM backends of the commonsense questions.

use crate::declare::{Relations, any, non_negative, one_of, positive, section};

section! {
    /// The LLM backends of the commonsense questions.
    ///
    /// Which one answers, and how the OpenAI-compatible HTTP client talks to its server.
    pub struct LlmConfig in "llm" {
        /// Which backend answers: `kb` (the knowledge base of where things are kept, offline,
        /// docs/commonsense.md), `prior` (ProcTHOR's statistics alone, offline), `local` (a
        /// GGUF model on the CPU, `local_model`) or `openai` (any OpenAI-compatible chat
        /// server).
        backend: String = "kb", one_of(&["kb", "prior", "local", "openai"]);
        /// The local backend's GGUF file, relative to the asset home unless absolute (the default
        /// is fetched by scripts/fetch-assets.sh).
        local_model: String = "models/smollm2/SmolLM2-135M-Instruct.Q4_1.gguf", any();
        /// How the local backend scores a carrier: `likelihood` (each option's mean token
        /// likelihood after the question) or `pmi` (that, divided by the option's likelihood after
        /// the same question about "something": how much the object raises it, domain-conditional
        /// PMI).
        local_scoring: String = "likelihood", one_of(&["likelihood", "pmi"]);
        /// The server's base URL, up to `/v1`; `$OPENAI_BASE_URL` overrides it (https needs the
        /// `tls` cargo feature).
        base_url: String = "https://api.openai.com/v1", any();
        /// The model asked (the default is the paper's).
        model: String = "gpt-4o", any();
        /// The environment variable holding the API key (sent as a bearer token when set).
        api_key_env: String = "OPENAI_API_KEY", any();
        /// Timeout of one request, seconds.
        timeout_s: f32 = 30.0, positive();
        /// Retries after a connection error, a timeout, a 429 or a 5xx.
        max_retries: u32 = 3, any();
        /// Wait before the first retry, seconds; doubled for each further one.
        backoff_s: f32 = 0.5, non_negative();
        /// The longest `Retry-After` honoured, seconds.
        max_retry_after_s: f32 = 30.0, non_negative();
        /// The response cache: `off`, `read` (use cached answers, store nothing) or `write` (use
        /// and store).
        cache: String = "write", one_of(&["off", "read", "write"]);
        /// Where cached responses live; empty: `llm-cache` in the asset home.
        cache_dir: String = "", any();
    }
}

impl Relations for LlmConfig {}
