//! The local backend: a small instruct model from a GGUF file, run on the CPU through
//! candle, that answers by scoring options instead of generating text.
//!
//! Each question becomes a chat prompt ending in the start of the answer ("A mug is most
//! likely found on or in the"); each option (" kitchen counter.") is scored by its mean
//! per-token log-likelihood after that prompt, and the scores are `exp` of it (a geometric
//! mean token probability, in (0, 1]). Small models choose far more reliably this way than
//! by free generation, and nothing needs parsing. The chat template's fixed start runs once,
//! at load; each prompt once from there (the last few prompts' states are kept: navigation
//! asks about the same target at every step, with other carriers); then all the options
//! run **batched**, in one forward pass over their token trie after the prompt's attention
//! keys and values ([`crate::llama`]): leading tokens options share are computed once, and
//! the weights are read once per question rather than once per option token. Scores are
//! kept in memory and, with a [`ResponseCache`], on disk.
//!
//! Supported: llama- and qwen2-architecture GGUFs with a byte-level BPE (`gpt2`)
//! tokenizer, whose vocabulary and merges are read from the GGUF itself (SmolLM / SmolLM2,
//! Llama 3, Qwen2 / Qwen2.5). Chat models whose vocabulary has `<|im_start|>` get the
//! ChatML template; others a plain "Question: … Answer: …" prompt.
//!
//! Deterministic: no sampling; the same file, question and options give the same scores.

use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

use candle_core::IndexOp;
use candle_core::quantized::gguf_file;
use oon_config::LlmConfig;
use tokenizers::models::bpe::{BPE, Vocab};
use tokenizers::{AddedToken, Tokenizer};

use crate::cache::ResponseCache;
use crate::llama::{Llama, Prefix};
use oon_core::{Commonsense, CommonsenseError, names::type_phrase};

/// Why a GGUF model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LocalModelError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// The file is not a GGUF model this backend can run.
    #[error("{path}: {field}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// The metadata key or part of the file at fault.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// How many prompts' attention caches are kept (a question asked again with other options,
/// as navigation does at every step, skips its prompt pass). About 2 MB each for SmolLM2.
const PROMPT_STATES: usize = 32;

/// The output projection runs over at most this many trie nodes at once: bounds the memory
/// of the logits (rows × vocabulary, 12 MB for SmolLM2).
const LOGIT_ROWS: usize = 64;

/// The model after a prompt: its attention keys and values, and the log-probabilities of
/// the next token.
#[derive(Clone)]
struct PromptState {
    prefix: Prefix,
    logp: Vec<f32>,
}

/// The local GGUF backend.
pub struct LocalLlm {
    model: Llama,
    tokenizer: Tokenizer,
    chatml: bool,
    name: String,
    /// Every prompt's fixed start (the chat template's system turn and the user turn's
    /// header), and the model after it: prompts run from there, always in the same two
    /// chunks, so a kept state is bit for bit what recomputing it gives.
    header: String,
    after_header: PromptState,
    prompts: Mutex<VecDeque<(String, PromptState)>>,
    cache: Option<ResponseCache>,
    memo: Mutex<HashMap<String, Vec<f32>>>,
    pmi: bool,
}

pub(crate) fn format_error(path: &Path, field: &str, reason: impl ToString) -> LocalModelError {
    LocalModelError::Format {
        path: path.to_owned(),
        field: field.to_owned(),
        reason: reason.to_string(),
    }
}

/// A text metadata value of the GGUF, empty when missing or not text.
fn meta_text<'c>(content: &'c gguf_file::Content, key: &str) -> &'c str {
    content
        .metadata
        .get(key)
        .and_then(|v| v.to_string().ok())
        .map_or("", String::as_str)
}

/// The byte-level BPE tokenizer stored in a GGUF's metadata.
fn gguf_tokenizer(path: &Path, content: &gguf_file::Content) -> Result<Tokenizer, LocalModelError> {
    let meta = |key: &str| {
        content
            .metadata
            .get(key)
            .ok_or_else(|| format_error(path, key, "missing"))
    };
    let model = meta("tokenizer.ggml.model")?
        .to_string()
        .map_err(|e| format_error(path, "tokenizer.ggml.model", e))?;
    if model != "gpt2" {
        return Err(format_error(
            path,
            "tokenizer.ggml.model",
            format!("{model:?}: only byte-level BPE (\"gpt2\") tokenizers are supported"),
        ));
    }
    let strings = |key: &str| -> Result<Vec<String>, LocalModelError> {
        meta(key)?
            .to_vec()
            .map_err(|e| format_error(path, key, e))?
            .iter()
            .map(|v| {
                v.to_string()
                    .cloned()
                    .map_err(|e| format_error(path, key, e))
            })
            .collect()
    };
    let tokens = strings("tokenizer.ggml.tokens")?;
    let merges: Vec<(String, String)> = strings("tokenizer.ggml.merges")?
        .into_iter()
        .map(|m| {
            m.split_once(' ')
                .map(|(a, b)| (a.to_owned(), b.to_owned()))
                .ok_or_else(|| format_error(path, "tokenizer.ggml.merges", format!("{m:?}")))
        })
        .collect::<Result<_, _>>()?;
    // Token type 3 is "control": chat markers such as <|im_start|>, matched whole.
    let types: Vec<i32> = match content.metadata.get("tokenizer.ggml.token_type") {
        Some(v) => v
            .to_vec()
            .map_err(|e| format_error(path, "tokenizer.ggml.token_type", e))?
            .iter()
            .map(|t| t.to_i32().unwrap_or(1))
            .collect(),
        None => Vec::new(),
    };
    let mut vocab = Vocab::default();
    for (i, t) in tokens.iter().enumerate() {
        vocab.insert(t.clone(), i as u32);
    }
    let bpe = BPE::builder()
        .vocab_and_merges(vocab, merges)
        .build()
        .map_err(|e| format_error(path, "tokenizer.ggml.merges", e))?;
    let mut tokenizer = Tokenizer::new(bpe);
    use tokenizers::pre_tokenizers::{byte_level::ByteLevel, sequence::Sequence, split};
    // How the text is split before BPE, by the GGUF's `tokenizer.ggml.pre` (as llama.cpp).
    let pre = meta_text(content, "tokenizer.ggml.pre");
    let digits = match pre {
        "qwen2" => Some(r"\p{N}"),
        "llama-bpe" | "llama3" => Some(r"\p{N}{1,3}"),
        _ => None,
    };
    if let Some(digits) = digits {
        // Qwen2 and Llama 3 split with their own expression, then map bytes.
        let pattern = format!(
            r"(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\r\n\p{{L}}\p{{N}}]?\p{{L}}+|{digits}| ?[^\s\p{{L}}\p{{N}}]+[\r\n]*|\s*[\r\n]+|\s+(?!\S)|\s+"
        );
        let splitter = split::Split::new(
            split::SplitPattern::Regex(pattern),
            tokenizers::SplitDelimiterBehavior::Isolated,
            false,
        )
        .map_err(|e| format_error(path, "tokenizer.ggml.pre", e))?;
        tokenizer.with_pre_tokenizer(Some(Sequence::new(vec![
            splitter.into(),
            ByteLevel::new(false, false, false).into(),
        ])));
    } else if pre == "smollm" {
        // SmolLM splits digits one by one before the GPT-2 rules.
        let digits = tokenizers::pre_tokenizers::digits::Digits::new(true);
        tokenizer.with_pre_tokenizer(Some(Sequence::new(vec![
            digits.into(),
            ByteLevel::new(false, false, true).into(),
        ])));
    } else {
        tokenizer.with_pre_tokenizer(Some(ByteLevel::new(false, false, true)));
    }
    tokenizer.with_decoder(Some(tokenizers::decoders::byte_level::ByteLevel::default()));
    let control: Vec<AddedToken> = tokens
        .iter()
        .zip(&types)
        .filter(|(_, t)| **t == 3)
        .map(|(s, _)| AddedToken::from(s.clone(), true))
        .collect();
    tokenizer
        .add_special_tokens(control)
        .map_err(|e| format_error(path, "tokenizer.ggml.token_type", e))?;
    Ok(tokenizer)
}

impl LocalLlm {
    /// Loads the model in the GGUF file at `path`; `cache` keeps scores across runs.
    pub fn new(path: &Path, cache: Option<ResponseCache>) -> Result<Self, LocalModelError> {
        let io = |source| LocalModelError::Io {
            path: path.to_owned(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(io)?;
        let content =
            gguf_file::Content::read(&mut file).map_err(|e| format_error(path, "header", e))?;
        let model = Llama::from_gguf(path, &content, &mut file)?;
        let tokenizer = gguf_tokenizer(path, &content)?;
        let chatml = tokenizer.token_to_id("<|im_start|>").is_some();
        let header = if chatml {
            "<|im_start|>system\nYou are a helpful AI assistant.<|im_end|>\n<|im_start|>user\n"
        } else {
            "Question:"
        };
        let ids = tokenizer
            .encode(header, false)
            .map_err(|e| format_error(path, "tokenizer.ggml.tokens", e))?
            .get_ids()
            .to_vec();
        let after_header = after(&model, &model.empty_prefix(), &ids)
            .map_err(|e| format_error(path, "tensors", e))?;
        let stem = path
            .file_stem()
            .map_or_else(|| "gguf".to_owned(), |s| s.to_string_lossy().into_owned());
        Ok(Self {
            model,
            tokenizer,
            chatml,
            name: format!("local:{stem}"),
            header: header.to_owned(),
            after_header,
            prompts: Mutex::new(VecDeque::new()),
            cache,
            memo: Mutex::new(HashMap::new()),
            pmi: false,
        })
    }

    /// The GGUF the config names: `llm.local_model`, relative to `home` unless absolute.
    pub fn model_path(cfg: &LlmConfig, home: &Path) -> PathBuf {
        let p = Path::new(&cfg.local_model);
        if p.is_absolute() {
            p.to_owned()
        } else {
            home.join(p)
        }
    }

    /// The prompt for `question`, ending with the start of the answer.
    pub fn prompt(&self, question: &str, answer_start: &str) -> String {
        if self.chatml {
            format!(
                "{}{question}<|im_end|>\n<|im_start|>assistant\n{answer_start}",
                self.header
            )
        } else {
            format!("{} {question}\nAnswer: {answer_start}", self.header)
        }
    }

    /// Scores carriers by domain-conditional PMI (`llm.local_scoring = "pmi"`): each
    /// option's likelihood after the question about the target divided by its likelihood
    /// after the same question about "something", so an option is not favoured for being a
    /// frequent word.
    pub fn with_pmi(mut self, pmi: bool) -> Self {
        self.pmi = pmi;
        if pmi {
            self.name.push_str("+pmi");
        }
        self
    }

    /// The token ids of `text` under the model's tokenizer (no special tokens added).
    pub fn encode(&self, text: &str) -> Result<Vec<u32>, CommonsenseError> {
        self.tokenizer
            .encode(text, false)
            .map(|e| e.get_ids().to_vec())
            .map_err(|e| CommonsenseError::Model(format!("tokenizing {text:?}: {e}")))
    }

    /// Each option's score after `prompt`: exp of its mean token log-likelihood.
    pub fn score_options(
        &self,
        prompt: &str,
        options: &[String],
    ) -> Result<Vec<f32>, CommonsenseError> {
        if options.is_empty() {
            return Ok(Vec::new());
        }
        let key = format!("{prompt}\u{1f}{}", options.join("\u{1e}"));
        if let Some(s) = self
            .memo
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&key)
        {
            return Ok(s.clone());
        }
        if let Some(s) = self
            .cache
            .as_ref()
            .and_then(|c| c.get(&self.name, "scores", &key))
            .and_then(|text| serde_json::from_str::<Vec<f32>>(&text).ok())
            .filter(|s| s.len() == options.len())
        {
            self.remember(key, &s);
            return Ok(s);
        }
        let scores = self.compute(prompt, options)?;
        if let (Some(c), Ok(text)) = (&self.cache, serde_json::to_string(&scores)) {
            c.put(&self.name, "scores", &key, &text);
        }
        self.remember(key, &scores);
        Ok(scores)
    }

    fn remember(&self, key: String, scores: &[f32]) {
        self.memo
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(key, scores.to_vec());
    }

    /// The model after `prompt`: kept, or run from the header's state (or from the start
    /// when `prompt` does not begin with the header).
    fn prompt_state(&self, prompt: &str) -> Result<PromptState, CommonsenseError> {
        let kept = self
            .prompts
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .iter()
            .find(|(p, _)| p == prompt)
            .map(|(_, s)| s.clone());
        if let Some(state) = kept {
            return Ok(state);
        }
        let (from, rest) = match prompt.strip_prefix(self.header.as_str()) {
            Some(rest) => (Some(&self.after_header), rest),
            None => (None, prompt),
        };
        let ids = self.encode(rest)?;
        let state = match (from, ids.is_empty()) {
            (Some(header), true) => header.clone(),
            (None, true) => {
                return Err(CommonsenseError::InvalidQuestion(
                    "an empty prompt".to_owned(),
                ));
            }
            (Some(header), false) => after(&self.model, &header.prefix, &ids)?,
            (None, false) => after(&self.model, &self.model.empty_prefix(), &ids)?,
        };
        let mut kept = self.prompts.lock().unwrap_or_else(PoisonError::into_inner);
        kept.push_back((prompt.to_owned(), state.clone()));
        if kept.len() > PROMPT_STATES {
            kept.pop_front();
        }
        Ok(state)
    }

    fn compute(&self, prompt: &str, options: &[String]) -> Result<Vec<f32>, CommonsenseError> {
        let option_ids: Vec<Vec<u32>> = options
            .iter()
            .map(|o| self.encode(o))
            .collect::<Result<_, _>>()?;
        if option_ids.iter().any(Vec::is_empty) {
            return Err(CommonsenseError::InvalidQuestion(
                "an empty option".to_owned(),
            ));
        }
        let state = self.prompt_state(prompt)?;
        // An option's first token is scored by the prompt's last position; its others by
        // the nodes of a token trie over the options' leading tokens, all run in one pass
        // after the prompt (each node sees the prompt and its own ancestors).
        let mut sums: Vec<f64> = option_ids
            .iter()
            .map(|ids| f64::from(token_log_prob(&state.logp, ids[0])))
            .collect();
        let mut tokens: Vec<u32> = Vec::new();
        let mut parents: Vec<Option<usize>> = Vec::new();
        let mut node_of: HashMap<(Option<usize>, u32), usize> = HashMap::new();
        // (node, the token it predicts, the option scored): one per option token after the first.
        let mut wanted: Vec<(usize, u32, usize)> = Vec::new();
        for (i, ids) in option_ids.iter().enumerate() {
            let mut parent = None;
            for pair in ids.windows(2) {
                let node = *node_of.entry((parent, pair[0])).or_insert_with(|| {
                    tokens.push(pair[0]);
                    parents.push(parent);
                    tokens.len() - 1
                });
                wanted.push((node, pair[1], i));
                parent = Some(node);
            }
        }
        if !tokens.is_empty() {
            let hidden = self.model.forward_tree(&state.prefix, &tokens, &parents)?;
            for rows in (0..tokens.len()).collect::<Vec<_>>().chunks(LOGIT_ROWS) {
                let first = rows[0];
                let logp = self
                    .model
                    .log_probs(&hidden.narrow(0, first, rows.len()).map_err(model_error)?)?;
                let logp: Vec<Vec<f32>> = logp.to_vec2().map_err(model_error)?;
                for &(node, next, i) in &wanted {
                    if let Some(row) = node.checked_sub(first).and_then(|r| logp.get(r)) {
                        sums[i] += f64::from(token_log_prob(row, next));
                    }
                }
            }
        }
        Ok(sums
            .iter()
            .zip(&option_ids)
            .map(|(s, ids)| (s / ids.len() as f64).exp() as f32)
            .collect())
    }
}

fn model_error(e: candle_core::Error) -> CommonsenseError {
    CommonsenseError::Model(e.to_string())
}

/// The log-probability of `token` under `logp` (−∞ for a token outside the vocabulary).
fn token_log_prob(logp: &[f32], token: u32) -> f32 {
    logp.get(token as usize)
        .copied()
        .unwrap_or(f32::NEG_INFINITY)
}

/// The model after `ids` run from `from`: the extended prefix and the next token's
/// log-probabilities.
fn after(model: &Llama, from: &Prefix, ids: &[u32]) -> Result<PromptState, CommonsenseError> {
    let (hidden, prefix) = model.forward(from, ids)?;
    let last = hidden.i(ids.len() - 1..ids.len()).map_err(model_error)?;
    let logp = model.log_probs(&last).and_then(|l| {
        l.flatten_all()
            .and_then(|l| l.to_vec1())
            .map_err(model_error)
    })?;
    Ok(PromptState { prefix, logp })
}

/// `target` with an article ("pillow" → "a pillow"; "the black cup" stays).
fn with_article(target: &str) -> String {
    let t = target.trim();
    let lower = t.to_lowercase();
    if ["a ", "an ", "the ", "some "]
        .iter()
        .any(|a| lower.starts_with(a))
    {
        t.to_owned()
    } else if lower.starts_with(['a', 'e', 'i', 'o', 'u']) {
        format!("an {t}")
    } else {
        format!("a {t}")
    }
}

/// `text` with its first letter upper case.
fn capitalized(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// A carrier's words for the prompt: its most frequent caption.
fn first_caption(captions: &[String]) -> &str {
    captions.first().map_or("", String::as_str)
}

impl Commonsense for LocalLlm {
    fn name(&self) -> &str {
        &self.name
    }

    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError> {
        let q = format!(
            "Is a {} a piece of furniture or a container that other objects are put on or in? \
             Answer yes or no.",
            captions.first().copied().unwrap_or("thing")
        );
        let s = self.score_options(&self.prompt(&q, ""), &["Yes".to_owned(), "No".to_owned()])?;
        Ok(s[0] > s[1])
    }

    fn rank_carriers_in_room(
        &self,
        target: &str,
        carriers: &[Vec<String>],
        room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        let place = room.map_or_else(String::new, |r| format!(" in the {}", type_phrase(r)));
        let options: Vec<String> = carriers
            .iter()
            .map(|c| format!(" {}.", first_caption(c).to_lowercase()))
            .collect();
        let ask = |target: &str| {
            let q = format!("Where is {target} most likely found in a home{place}?");
            // The answer restates the object just before the option: small models then
            // score the place for that object rather than for the question's last words.
            let answer = format!("{} is most likely found on or in the", capitalized(target));
            self.score_options(&self.prompt(&q, &answer), &options)
        };
        let scores = ask(&with_article(target))?;
        if !self.pmi {
            return Ok(scores);
        }
        let neutral = ask("something")?;
        Ok(scores
            .iter()
            .zip(&neutral)
            .map(|(s, n)| s / n.max(f32::MIN_POSITIVE))
            .collect())
    }

    fn room_type(
        &self,
        object_captions: &[&str],
        room_types: &[String],
    ) -> Result<usize, CommonsenseError> {
        oon_core::commonsense::require_room_types(room_types)?;
        let kinds: Vec<String> = room_types.iter().map(|r| type_phrase(r)).collect();
        let things: Vec<String> = object_captions.iter().map(|c| with_article(c)).collect();
        let things = things.join(", ");
        // Listing the types in the question biases a small model to the first of them.
        let q = format!("Which type of room has {things}?");
        let options: Vec<String> = kinds.iter().map(|k| format!(" {k}.")).collect();
        let s = self.score_options(&self.prompt(&q, "It is the"), &options)?;
        Ok(oon_core::commonsense::best_index(&s))
    }
}
