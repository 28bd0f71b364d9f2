//! A TensorFlow.js graph model read and run through candle.
//!
//! A TF.js graph model is a `model.json` — the graph's nodes (`modelTopology.node`: name, op,
//! inputs, attributes), a weight manifest (`weightsManifest`: the binary files and, in their
//! order, each weight's name, shape, dtype and quantisation) and a signature naming the inputs
//! and outputs — and the binary files it names, beside it. [`GraphModel::load`] reads both and
//! checks them whole before anything runs: every node's op must be one this interpreter knows
//! (exactly those NanoDet's converted graph uses; any other is refused by name), every input
//! must name a node, every constant must be in the manifest, and the binary files must hold
//! exactly the bytes the manifest describes. [`GraphModel::run`] evaluates the nodes the
//! outputs need, in dependency order, freeing each value after its last use.
//!
//! Float tensors are candle tensors (f32 on the CPU); integer tensors (shapes, axes,
//! paddings, permutations) are plain data, since the graph only computes shapes with them.
//! Layouts are TensorFlow's: `Conv2D`, `MaxPool` and `ResizeBilinear` take NHWC and are run
//! as candle's NCHW kernels between two permutations; a `Conv2D` filter is HWIO.

use crate::DetectError;
use base64::Engine as _;
use candle_core::{Device, Tensor};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// A value flowing along the graph's edges.
#[derive(Debug, Clone)]
pub enum Value {
    /// A float tensor.
    Float(Tensor),
    /// An integer tensor: its shape and its values, row-major.
    Int {
        /// Dimensions.
        shape: Vec<usize>,
        /// Values, row-major.
        data: Vec<i64>,
    },
}

/// What a node does, with its attributes parsed.
#[derive(Debug, Clone, PartialEq)]
enum Op {
    Placeholder,
    Const,
    Identity,
    Pad,
    PadV2,
    Transpose,
    Conv2D {
        stride: usize,
        dilation: usize,
    },
    Add,
    LeakyRelu {
        alpha: f64,
    },
    MaxPool {
        kernel: (usize, usize),
        stride: (usize, usize),
    },
    ConcatV2,
    ResizeBilinear {
        align_corners: bool,
    },
    SplitV {
        outputs: usize,
    },
    Sigmoid,
    Reshape,
    SparseToDense,
}

#[derive(Debug)]
struct Node {
    name: String,
    op_name: String,
    op: Op,
    /// (node index, output index) per input.
    inputs: Vec<(usize, usize)>,
}

/// A loaded TF.js graph model.
#[derive(Debug)]
pub struct GraphModel {
    file: PathBuf,
    nodes: Vec<Node>,
    constants: HashMap<usize, Value>,
    /// The graph's input: its name and node index.
    input: (String, usize),
    /// Outputs by signature name (`Identity:0`): (node, output index).
    outputs: BTreeMap<String, (usize, usize)>,
    /// Nodes in evaluation order (each after its inputs), only those the outputs need.
    order: Vec<usize>,
    /// For each node, how many times its values are read (inputs of later nodes and outputs).
    uses: Vec<usize>,
}

#[derive(Deserialize)]
struct ModelFile {
    #[serde(rename = "modelTopology")]
    topology: Topology,
    #[serde(rename = "weightsManifest")]
    manifest: Vec<ManifestGroup>,
    signature: Option<Signature>,
}

#[derive(Deserialize)]
struct Topology {
    node: Vec<NodeDef>,
}

#[derive(Deserialize)]
struct NodeDef {
    name: String,
    op: String,
    #[serde(default)]
    input: Vec<String>,
    #[serde(default)]
    attr: serde_json::Map<String, serde_json::Value>,
}

#[derive(Deserialize)]
struct ManifestGroup {
    paths: Vec<String>,
    weights: Vec<WeightSpec>,
}

#[derive(Deserialize)]
struct WeightSpec {
    name: String,
    shape: Vec<usize>,
    dtype: String,
    #[serde(default)]
    quantization: Option<Quantization>,
}

#[derive(Deserialize)]
struct Quantization {
    dtype: String,
}

#[derive(Deserialize)]
struct Signature {
    #[serde(default)]
    outputs: BTreeMap<String, serde_json::Value>,
}

/// The IEEE half-precision number with bits `h`, as f32.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = u32::from(h >> 15) << 31;
    let exp = u32::from((h >> 10) & 0x1f);
    let frac = u32::from(h & 0x3ff);
    let bits = match (exp, frac) {
        (0, 0) => sign,
        // Subnormal: f · 2⁻²⁴, exactly representable in f32.
        (0, f) => (f as f32 * f32::from_bits(0x3380_0000)).to_bits() | sign,
        (0x1f, f) => sign | 0x7f80_0000 | (f << 13),
        (e, f) => sign | ((e + 127 - 15) << 23) | (f << 13),
    };
    f32::from_bits(bits)
}

fn node_error(file: &Path, node: &str, reason: impl Into<String>) -> DetectError {
    DetectError::Node {
        file: file.to_owned(),
        node: node.to_owned(),
        reason: reason.into(),
    }
}

fn file_error(file: &Path, reason: impl Into<String>) -> DetectError {
    DetectError::File {
        file: file.to_owned(),
        reason: reason.into(),
    }
}

/// An attribute's list of integers (`{"list": {"i": ["1", "2"]}}`).
fn attr_ints(attr: &serde_json::Map<String, serde_json::Value>, key: &str) -> Option<Vec<i64>> {
    let list = attr.get(key)?.get("list")?;
    let Some(items) = list.get("i") else {
        return Some(Vec::new());
    };
    items
        .as_array()?
        .iter()
        .map(|v| match v {
            serde_json::Value::String(s) => s.parse().ok(),
            serde_json::Value::Number(n) => n.as_i64(),
            _ => None,
        })
        .collect()
}

/// An attribute's string (`{"s": base64}`).
fn attr_string(attr: &serde_json::Map<String, serde_json::Value>, key: &str) -> Option<String> {
    let s = attr.get(key)?.get("s")?.as_str()?;
    let bytes = base64::engine::general_purpose::STANDARD.decode(s).ok()?;
    String::from_utf8(bytes).ok()
}

fn attr_bool(attr: &serde_json::Map<String, serde_json::Value>, key: &str) -> Option<bool> {
    attr.get(key)?.get("b")?.as_bool()
}

fn attr_float(attr: &serde_json::Map<String, serde_json::Value>, key: &str) -> Option<f64> {
    attr.get(key)?.get("f")?.as_f64()
}

/// Parses a node's op and attributes, refusing an op or an attribute this interpreter does not
/// implement.
fn parse_op(file: &Path, def: &NodeDef) -> Result<Op, DetectError> {
    let err = |reason: String| node_error(file, &def.name, reason);
    let a = &def.attr;
    let nhwc = |a: &serde_json::Map<String, serde_json::Value>| -> Result<(), DetectError> {
        match attr_string(a, "data_format").as_deref() {
            None | Some("NHWC") => Ok(()),
            Some(other) => Err(err(format!("{}: data_format {other} (only NHWC)", def.op))),
        }
    };
    let valid = |a: &serde_json::Map<String, serde_json::Value>| -> Result<(), DetectError> {
        match attr_string(a, "padding").as_deref() {
            Some("VALID") => Ok(()),
            other => Err(err(format!(
                "{}: padding {} (only VALID: the graph pads explicitly)",
                def.op,
                other.unwrap_or("missing")
            ))),
        }
    };
    let four = |key: &str| -> Result<[usize; 4], DetectError> {
        let v = attr_ints(a, key).unwrap_or_else(|| vec![1, 1, 1, 1]);
        let v: Vec<usize> = v.into_iter().map(|x| x.max(0) as usize).collect();
        <[usize; 4]>::try_from(v.as_slice())
            .map_err(|_| err(format!("{}: {key} must have 4 entries", def.op)))
    };
    Ok(match def.op.as_str() {
        "Placeholder" => Op::Placeholder,
        "Const" => Op::Const,
        "Identity" => Op::Identity,
        "Pad" => Op::Pad,
        "PadV2" => Op::PadV2,
        "Transpose" => Op::Transpose,
        "Conv2D" => {
            nhwc(a)?;
            valid(a)?;
            let s = four("strides")?;
            let d = four("dilations")?;
            if s[0] != 1 || s[3] != 1 || s[1] != s[2] || d[1] != d[2] || d[0] != 1 || d[3] != 1 {
                return Err(err(format!(
                    "Conv2D: strides {s:?} / dilations {d:?} (only equal in height and width)"
                )));
            }
            Op::Conv2D {
                stride: s[1],
                dilation: d[1],
            }
        }
        "Add" | "AddV2" => Op::Add,
        "LeakyRelu" => Op::LeakyRelu {
            alpha: attr_float(a, "alpha").unwrap_or(0.2),
        },
        "MaxPool" => {
            nhwc(a)?;
            valid(a)?;
            let k = four("ksize")?;
            let s = four("strides")?;
            if k[0] != 1 || k[3] != 1 || s[0] != 1 || s[3] != 1 {
                return Err(err(format!("MaxPool: ksize {k:?} / strides {s:?}")));
            }
            Op::MaxPool {
                kernel: (k[1], k[2]),
                stride: (s[1], s[2]),
            }
        }
        "ConcatV2" => Op::ConcatV2,
        "ResizeBilinear" => {
            let align_corners = attr_bool(a, "align_corners").unwrap_or(false);
            let half_pixel = attr_bool(a, "half_pixel_centers").unwrap_or(false);
            if align_corners == half_pixel {
                return Err(err(format!(
                    "ResizeBilinear: align_corners {align_corners} with half_pixel_centers \
                     {half_pixel} (only one of the two)"
                )));
            }
            Op::ResizeBilinear { align_corners }
        }
        "SplitV" => Op::SplitV {
            outputs: a
                .get("num_split")
                .and_then(|v| v.get("i"))
                .and_then(|v| match v {
                    serde_json::Value::String(s) => s.parse().ok(),
                    serde_json::Value::Number(n) => n.as_u64().map(|n| n as usize),
                    _ => None,
                })
                .ok_or_else(|| err("SplitV: no num_split".to_owned()))?,
        },
        "Sigmoid" => Op::Sigmoid,
        "Reshape" => Op::Reshape,
        "SparseToDense" => Op::SparseToDense,
        other => return Err(err(format!("unknown op {other}"))),
    })
}

/// Reads the weight bytes of one manifest entry.
fn decode_weight(file: &Path, spec: &WeightSpec, bytes: &[u8]) -> Result<Value, DetectError> {
    let count: usize = spec.shape.iter().product();
    match (
        spec.dtype.as_str(),
        spec.quantization.as_ref().map(|q| q.dtype.as_str()),
    ) {
        ("float32", None) => {
            let data: Vec<f32> = bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            float_tensor(file, &spec.name, data, &spec.shape)
        }
        ("float32", Some("float16")) => {
            let data: Vec<f32> = bytes
                .chunks_exact(2)
                .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]])))
                .collect();
            float_tensor(file, &spec.name, data, &spec.shape)
        }
        ("int32", None) => Ok(Value::Int {
            shape: spec.shape.clone(),
            data: bytes
                .chunks_exact(4)
                .map(|c| i64::from(i32::from_le_bytes([c[0], c[1], c[2], c[3]])))
                .collect(),
        }),
        (dtype, q) => Err(node_error(
            file,
            &spec.name,
            format!(
                "weight dtype {dtype}{} is not supported ({count} values)",
                q.map(|q| format!(" quantised as {q}")).unwrap_or_default()
            ),
        )),
    }
}

fn float_tensor(
    file: &Path,
    name: &str,
    data: Vec<f32>,
    shape: &[usize],
) -> Result<Value, DetectError> {
    Tensor::from_vec(data, shape, &Device::Cpu)
        .map(Value::Float)
        .map_err(|e| node_error(file, name, e.to_string()))
}

fn bytes_per_value(spec: &WeightSpec) -> usize {
    match spec.quantization.as_ref().map(|q| q.dtype.as_str()) {
        Some("float16" | "uint16") => 2,
        Some("uint8") => 1,
        _ => 4,
    }
}

/// `name` or `name:k` → (name, k).
fn split_input(input: &str) -> (&str, usize) {
    match input.rsplit_once(':') {
        Some((name, k)) => match k.parse() {
            Ok(k) => (name, k),
            Err(_) => (input, 0),
        },
        None => (input, 0),
    }
}

impl GraphModel {
    /// Reads `model.json` at `file` and the weight files it names (beside it), and checks the
    /// whole graph: errors name the file and the node.
    pub fn load(file: &Path) -> Result<Self, DetectError> {
        let text = std::fs::read_to_string(file).map_err(|e| file_error(file, e.to_string()))?;
        let model: ModelFile = serde_json::from_str(&text)
            .map_err(|e| file_error(file, format!("not a TF.js graph model: {e}")))?;
        let dir = file.parent().unwrap_or(Path::new("."));

        // The weights, group by group: each group's files concatenated, its weights in order.
        let mut weights: HashMap<String, Value> = HashMap::new();
        for (g, group) in model.manifest.iter().enumerate() {
            let mut bytes = Vec::new();
            for path in &group.paths {
                let bin = dir.join(path);
                let data = std::fs::read(&bin).map_err(|e| {
                    file_error(
                        file,
                        format!("weightsManifest[{g}].paths: {}: {e}", bin.display()),
                    )
                })?;
                bytes.extend_from_slice(&data);
            }
            let needed: usize = group
                .weights
                .iter()
                .map(|w| w.shape.iter().product::<usize>() * bytes_per_value(w))
                .sum();
            if bytes.len() != needed {
                let paths = group.paths.join(", ");
                return Err(file_error(
                    &dir.join(group.paths.first().map(String::as_str).unwrap_or("")),
                    format!(
                        "{} ({paths}): holds {} bytes, the manifest's {} weights need {needed}{}",
                        if bytes.len() < needed {
                            "truncated"
                        } else {
                            "too long"
                        },
                        bytes.len(),
                        group.weights.len(),
                        if bytes.len() < needed {
                            ""
                        } else {
                            " (a different model?)"
                        }
                    ),
                ));
            }
            let mut at = 0;
            for spec in &group.weights {
                let n = spec.shape.iter().product::<usize>() * bytes_per_value(spec);
                let value = decode_weight(file, spec, &bytes[at..at + n])?;
                at += n;
                weights.insert(spec.name.clone(), value);
            }
        }

        // The nodes, by name.
        let index: HashMap<&str, usize> = model
            .topology
            .node
            .iter()
            .enumerate()
            .map(|(i, n)| (n.name.as_str(), i))
            .collect();
        let mut nodes = Vec::with_capacity(model.topology.node.len());
        let mut constants = HashMap::new();
        let mut placeholders = Vec::new();
        for (i, def) in model.topology.node.iter().enumerate() {
            let op = parse_op(file, def)?;
            let mut inputs = Vec::new();
            for input in &def.input {
                if input.starts_with('^') {
                    continue; // a control dependency: nothing flows
                }
                let (name, k) = split_input(input);
                let Some(&j) = index.get(name) else {
                    return Err(node_error(
                        file,
                        &def.name,
                        format!("input {input:?} names no node"),
                    ));
                };
                inputs.push((j, k));
            }
            match op {
                Op::Const => {
                    let Some(value) = weights.remove(&def.name) else {
                        return Err(node_error(
                            file,
                            &def.name,
                            "a constant whose weight is not in the weights manifest",
                        ));
                    };
                    constants.insert(i, value);
                }
                Op::Placeholder => placeholders.push(i),
                _ => {}
            }
            nodes.push(Node {
                name: def.name.clone(),
                op_name: def.op.clone(),
                op,
                inputs,
            });
        }
        let [input] = placeholders.as_slice() else {
            return Err(file_error(
                file,
                format!(
                    "the graph has {} inputs (Placeholder nodes); one is supported",
                    placeholders.len()
                ),
            ));
        };

        let mut outputs = BTreeMap::new();
        let signature = model
            .signature
            .ok_or_else(|| file_error(file, "no signature: the outputs are not named"))?;
        for name in signature.outputs.keys() {
            let (node, k) = split_input(name);
            let Some(&j) = index.get(node) else {
                return Err(file_error(
                    file,
                    format!("signature.outputs: {name:?} names no node"),
                ));
            };
            outputs.insert(name.clone(), (j, k));
        }
        if outputs.is_empty() {
            return Err(file_error(file, "signature.outputs is empty"));
        }

        // Evaluation order: depth first from the outputs (iteratively), each node after its
        // inputs; a cycle is an error.
        let mut order = Vec::new();
        let mut state = vec![0u8; nodes.len()]; // 0 new, 1 on the stack, 2 done
        for &(root, _) in outputs.values() {
            let mut stack = vec![(root, 0usize)];
            while let Some((n, next)) = stack.pop() {
                if next == 0 {
                    if state[n] == 2 {
                        continue;
                    }
                    state[n] = 1;
                }
                if let Some(&(m, _)) = nodes[n].inputs.get(next) {
                    stack.push((n, next + 1));
                    match state[m] {
                        0 => stack.push((m, 0)),
                        1 => {
                            return Err(node_error(file, &nodes[n].name, "the graph has a cycle"));
                        }
                        _ => {}
                    }
                } else {
                    state[n] = 2;
                    order.push(n);
                }
            }
        }
        let mut uses = vec![0usize; nodes.len()];
        for &n in &order {
            for &(m, _) in &nodes[n].inputs {
                uses[m] += 1;
            }
        }
        for &(n, _) in outputs.values() {
            uses[n] += 1;
        }
        let input = (nodes[*input].name.clone(), *input);
        Ok(Self {
            file: file.to_owned(),
            nodes,
            constants,
            input,
            outputs,
            order,
            uses,
        })
    }

    /// The graph's input node's name.
    pub fn input_name(&self) -> &str {
        &self.input.0
    }

    /// The outputs' names (`Identity:0`, …), sorted.
    pub fn output_names(&self) -> impl Iterator<Item = &str> {
        self.outputs.keys().map(String::as_str)
    }

    /// Evaluates the graph on `input` (the Placeholder's value); the outputs by name.
    pub fn run(&self, input: &Tensor) -> Result<BTreeMap<String, Tensor>, DetectError> {
        let mut values: Vec<Option<Vec<Value>>> = vec![None; self.nodes.len()];
        let mut left = self.uses.clone();
        for &n in &self.order {
            let node = &self.nodes[n];
            let args: Vec<Value> = node
                .inputs
                .iter()
                .map(|&(m, k)| {
                    values[m]
                        .as_ref()
                        .and_then(|v| v.get(k))
                        .cloned()
                        .ok_or_else(|| {
                            self.run_error(
                                node,
                                format!("input {} has no output {k}", self.nodes[m].name),
                            )
                        })
                })
                .collect::<Result<_, _>>()?;
            for &(m, _) in &node.inputs {
                left[m] -= 1;
                if left[m] == 0 {
                    values[m] = None;
                }
            }
            let out = match node.op {
                Op::Placeholder => vec![Value::Float(input.clone())],
                Op::Const => vec![self.constants[&n].clone()],
                _ => eval(&node.op, args).map_err(|reason| self.run_error(node, reason))?,
            };
            values[n] = Some(out);
        }
        let mut result = BTreeMap::new();
        for (name, &(n, k)) in &self.outputs {
            match values[n].as_ref().and_then(|v| v.get(k)) {
                Some(Value::Float(t)) => {
                    result.insert(name.clone(), t.clone());
                }
                _ => {
                    return Err(self.run_error(
                        &self.nodes[n],
                        format!("output {name} is not a float tensor"),
                    ));
                }
            }
        }
        Ok(result)
    }

    fn run_error(&self, node: &Node, reason: String) -> DetectError {
        DetectError::Run {
            file: self.file.clone(),
            node: node.name.clone(),
            op: node.op_name.clone(),
            reason,
        }
    }
}

fn float(v: &Value, what: &str) -> Result<Tensor, String> {
    match v {
        Value::Float(t) => Ok(t.clone()),
        Value::Int { .. } => Err(format!("{what} must be a float tensor")),
    }
}

fn ints<'a>(v: &'a Value, what: &str) -> Result<(&'a [usize], &'a [i64]), String> {
    match v {
        Value::Int { shape, data } => Ok((shape, data)),
        Value::Float(_) => Err(format!("{what} must be an integer tensor")),
    }
}

fn ce(e: candle_core::Error) -> String {
    e.to_string()
}

/// An axis, negative counting from the end.
fn axis(a: i64, rank: usize) -> Result<usize, String> {
    let r = rank as i64;
    let a = if a < 0 { a + r } else { a };
    if (0..r.max(1)).contains(&a) {
        Ok(a as usize)
    } else {
        Err(format!("axis {a} out of range for rank {rank}"))
    }
}

/// Pads every dimension of `x` by `paddings` ([rank, 2]: before, after) with `value`.
fn pad(x: &Tensor, paddings: (&[usize], &[i64]), value: f32) -> Result<Tensor, String> {
    let rank = x.rank();
    if paddings.0 != [rank, 2] {
        return Err(format!(
            "paddings of shape {:?} for rank {rank}",
            paddings.0
        ));
    }
    let mut x = x.clone();
    for d in 0..rank {
        let (before, after) = (paddings.1[2 * d], paddings.1[2 * d + 1]);
        if before < 0 || after < 0 {
            return Err(format!("negative padding {before}, {after}"));
        }
        for (n, first) in [(before as usize, true), (after as usize, false)] {
            if n == 0 {
                continue;
            }
            let mut dims = x.dims().to_vec();
            dims[d] = n;
            let fill = Tensor::full(value, dims, x.device()).map_err(ce)?;
            let parts = if first { [&fill, &x] } else { [&x, &fill] };
            x = Tensor::cat(&parts, d).map_err(ce)?;
        }
    }
    Ok(x)
}

/// Broadcasting elementwise sum of two integer tensors (one may be a scalar or both the same
/// shape).
fn add_ints(a: (&[usize], &[i64]), b: (&[usize], &[i64])) -> Result<Value, String> {
    let (shape, data) = if a.1.len() == 1 && b.1.len() != 1 {
        (b.0.to_vec(), b.1.iter().map(|x| x + a.1[0]).collect())
    } else if b.1.len() == 1 {
        (a.0.to_vec(), a.1.iter().map(|x| x + b.1[0]).collect())
    } else if a.0 == b.0 {
        (
            a.0.to_vec(),
            a.1.iter().zip(b.1).map(|(x, y)| x + y).collect(),
        )
    } else {
        return Err(format!(
            "integer shapes {:?} and {:?} do not broadcast",
            a.0, b.0
        ));
    };
    Ok(Value::Int { shape, data })
}

/// Resolves a reshape target (one −1 inferred) for `count` values.
fn reshape_dims(target: &[i64], count: usize) -> Result<Vec<usize>, String> {
    let known: i64 = target.iter().filter(|&&d| d >= 0).product();
    let unknown = target.iter().filter(|&&d| d == -1).count();
    if target.iter().any(|&d| d < -1) || unknown > 1 {
        return Err(format!("reshape to {target:?}"));
    }
    target
        .iter()
        .map(|&d| {
            if d >= 0 {
                Ok(d as usize)
            } else if known > 0 && count as i64 % known == 0 {
                Ok((count as i64 / known) as usize)
            } else {
                Err(format!("cannot reshape {count} values to {target:?}"))
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .and_then(|dims| {
            if dims.iter().product::<usize>() == count {
                Ok(dims)
            } else {
                Err(format!("cannot reshape {count} values to {target:?}"))
            }
        })
}

/// Runs one op on its arguments.
fn eval(op: &Op, args: Vec<Value>) -> Result<Vec<Value>, String> {
    let arg = |i: usize| args.get(i).ok_or_else(|| format!("missing input {i}"));
    Ok(vec![match op {
        Op::Placeholder | Op::Const => unreachable!("evaluated by the caller"),
        Op::Identity => arg(0)?.clone(),
        Op::Pad => Value::Float(pad(
            &float(arg(0)?, "input")?,
            ints(arg(1)?, "paddings")?,
            0.0,
        )?),
        Op::PadV2 => {
            let value = float(arg(2)?, "constant_values")?;
            let value = value
                .flatten_all()
                .and_then(|v| v.to_vec1::<f32>())
                .map_err(ce)?;
            let [value] = value.as_slice() else {
                return Err("constant_values must be one number".to_owned());
            };
            Value::Float(pad(
                &float(arg(0)?, "input")?,
                ints(arg(1)?, "paddings")?,
                *value,
            )?)
        }
        Op::Transpose => {
            let x = float(arg(0)?, "input")?;
            let (_, perm) = ints(arg(1)?, "perm")?;
            let perm: Vec<usize> = perm
                .iter()
                .map(|&p| axis(p, x.rank()))
                .collect::<Result<_, _>>()?;
            Value::Float(x.permute(perm).and_then(|t| t.contiguous()).map_err(ce)?)
        }
        Op::Conv2D { stride, dilation } => {
            let x = float(arg(0)?, "input")?;
            let w = float(arg(1)?, "filter")?;
            let (_, _, _, c) = x.dims4().map_err(ce)?;
            let (_, _, i, _) = w.dims4().map_err(ce)?;
            if i == 0 || c % i != 0 {
                return Err(format!("{c} input channels for a filter of {i}"));
            }
            let x = x.permute((0, 3, 1, 2)).map_err(ce)?;
            let w = w
                .permute((3, 2, 0, 1))
                .and_then(|t| t.contiguous())
                .map_err(ce)?;
            let y = x
                .contiguous()
                .and_then(|x| x.conv2d(&w, 0, *stride, *dilation, c / i))
                .map_err(ce)?;
            Value::Float(
                y.permute((0, 2, 3, 1))
                    .and_then(|t| t.contiguous())
                    .map_err(ce)?,
            )
        }
        Op::Add => match (arg(0)?, arg(1)?) {
            (Value::Float(a), Value::Float(b)) => Value::Float(a.broadcast_add(b).map_err(ce)?),
            (a @ Value::Int { .. }, b @ Value::Int { .. }) => {
                add_ints(ints(a, "a")?, ints(b, "b")?)?
            }
            _ => return Err("adds a float and an integer tensor".to_owned()),
        },
        Op::LeakyRelu { alpha } => {
            let x = float(arg(0)?, "input")?;
            let neg = (&x * *alpha).map_err(ce)?;
            Value::Float(
                if *alpha <= 1.0 {
                    x.maximum(&neg)
                } else {
                    x.minimum(&neg)
                }
                .map_err(ce)?,
            )
        }
        Op::MaxPool { kernel, stride } => {
            let x = float(arg(0)?, "input")?;
            let y = x
                .permute((0, 3, 1, 2))
                .and_then(|t| t.contiguous())
                .and_then(|t| t.max_pool2d_with_stride(*kernel, *stride))
                .and_then(|t| t.permute((0, 2, 3, 1)))
                .and_then(|t| t.contiguous())
                .map_err(ce)?;
            Value::Float(y)
        }
        Op::ConcatV2 => {
            let (last, parts) = args.split_last().ok_or("no inputs")?;
            let (_, a) = ints(last, "axis")?;
            let [a] = a else {
                return Err("axis must be one number".to_owned());
            };
            let parts: Vec<Tensor> = parts
                .iter()
                .map(|p| float(p, "input"))
                .collect::<Result<_, _>>()?;
            let first = parts.first().ok_or("nothing to concatenate")?;
            let a = axis(*a, first.rank())?;
            Value::Float(Tensor::cat(&parts, a).map_err(ce)?)
        }
        Op::ResizeBilinear { align_corners } => {
            let x = float(arg(0)?, "images")?;
            let (_, size) = ints(arg(1)?, "size")?;
            let [h, w] = size else {
                return Err(format!("size {size:?} must be two numbers"));
            };
            if *h <= 0 || *w <= 0 {
                return Err(format!("size {size:?}"));
            }
            let y = x
                .permute((0, 3, 1, 2))
                .and_then(|t| t.contiguous())
                .and_then(|t| t.upsample_bilinear2d(*h as usize, *w as usize, *align_corners))
                .and_then(|t| t.permute((0, 2, 3, 1)))
                .and_then(|t| t.contiguous())
                .map_err(ce)?;
            Value::Float(y)
        }
        Op::SplitV { outputs } => {
            let x = float(arg(0)?, "value")?;
            let (_, sizes) = ints(arg(1)?, "size_splits")?;
            let (_, dim) = ints(arg(2)?, "split_dim")?;
            let [dim] = dim else {
                return Err("split_dim must be one number".to_owned());
            };
            let d = axis(*dim, x.rank())?;
            let total = x.dim(d).map_err(ce)?;
            if sizes.len() != *outputs || sizes.iter().filter(|&&s| s == -1).count() > 1 {
                return Err(format!("size_splits {sizes:?} for {outputs} outputs"));
            }
            let known: i64 = sizes.iter().filter(|&&s| s >= 0).sum();
            let mut at = 0usize;
            let mut out = Vec::with_capacity(sizes.len());
            for &s in sizes {
                let n = if s >= 0 { s } else { total as i64 - known };
                if n < 0 || at + n as usize > total {
                    return Err(format!("size_splits {sizes:?} for a dimension of {total}"));
                }
                out.push(Value::Float(
                    x.narrow(d, at, n as usize)
                        .and_then(|t| t.contiguous())
                        .map_err(ce)?,
                ));
                at += n as usize;
            }
            if at != total {
                return Err(format!("size_splits {sizes:?} for a dimension of {total}"));
            }
            return Ok(out);
        }
        Op::Sigmoid => {
            let x = float(arg(0)?, "input")?;
            Value::Float(
                x.neg()
                    .and_then(|t| t.exp())
                    .and_then(|t| t + 1.0)
                    .and_then(|t| t.recip())
                    .map_err(ce)?,
            )
        }
        Op::Reshape => {
            let (_, target) = ints(arg(1)?, "shape")?;
            match arg(0)? {
                Value::Float(x) => {
                    let dims = reshape_dims(target, x.elem_count())?;
                    Value::Float(x.reshape(dims).map_err(ce)?)
                }
                Value::Int { data, .. } => Value::Int {
                    shape: reshape_dims(target, data.len())?,
                    data: data.clone(),
                },
            }
        }
        Op::SparseToDense => {
            let (ishape, indices) = ints(arg(0)?, "sparse_indices")?;
            let (_, out_shape) = ints(arg(1)?, "output_shape")?;
            let (_, values) = ints(arg(2)?, "sparse_values")?;
            let (_, default) = ints(arg(3)?, "default_value")?;
            let [default] = default else {
                return Err("default_value must be one number".to_owned());
            };
            let dims: Vec<usize> = out_shape
                .iter()
                .map(|&d| usize::try_from(d).map_err(|_| format!("output_shape {out_shape:?}")))
                .collect::<Result<_, _>>()?;
            let mut data = vec![*default; dims.iter().product()];
            let rank = dims.len();
            let per = if ishape.len() == 2 { ishape[1] } else { 1 };
            if per != rank.max(1) && !indices.is_empty() {
                return Err(format!("indices of shape {ishape:?} for rank {rank}"));
            }
            for (k, index) in indices.chunks(per.max(1)).enumerate() {
                let mut flat = 0usize;
                for (d, &i) in index.iter().enumerate() {
                    let size = dims.get(d).copied().unwrap_or(1);
                    if i < 0 || i as usize >= size {
                        return Err(format!("index {index:?} outside {dims:?}"));
                    }
                    flat = flat * size + i as usize;
                }
                let v = if values.len() == 1 {
                    values[0]
                } else {
                    *values.get(k).ok_or("fewer values than indices")?
                };
                data[flat] = v;
            }
            Value::Int { shape: dims, data }
        }
    }])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(data: &[f32], shape: &[usize]) -> Value {
        Value::Float(Tensor::from_vec(data.to_vec(), shape, &Device::Cpu).unwrap())
    }

    fn i(data: &[i64], shape: &[usize]) -> Value {
        Value::Int {
            shape: shape.to_vec(),
            data: data.to_vec(),
        }
    }

    fn scalar(v: i64) -> Value {
        i(&[v], &[])
    }

    fn out(v: &Value) -> (Vec<usize>, Vec<f32>) {
        match v {
            Value::Float(t) => (
                t.dims().to_vec(),
                t.flatten_all().unwrap().to_vec1().unwrap(),
            ),
            Value::Int { .. } => panic!("an integer tensor"),
        }
    }

    fn one(op: Op, args: Vec<Value>) -> (Vec<usize>, Vec<f32>) {
        let v = eval(&op, args).unwrap();
        assert_eq!(v.len(), 1);
        out(&v[0])
    }

    #[test]
    fn half_floats_decode() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0xc000), -2.0);
        assert_eq!(f16_to_f32(0x3555), 0.333_251_95);
        assert_eq!(f16_to_f32(0x0001), 5.960_464_5e-8); // the smallest subnormal
        assert_eq!(f16_to_f32(0x7bff), 65504.0);
        assert_eq!(f16_to_f32(0xfc00), f32::NEG_INFINITY);
        assert_eq!(f16_to_f32(0x8000).to_bits(), (-0.0f32).to_bits());
    }

    /// A 3×3 NHWC image with one channel, a 2×2 HWIO filter of two output channels, VALID,
    /// stride 1: each output computed by hand.
    #[test]
    fn conv2d_nhwc_hwio_by_hand() {
        let x = t(&[1., 2., 3., 4., 5., 6., 7., 8., 9.], &[1, 3, 3, 1]);
        // filter[h][w][in][out]: out 0 = [[1, 0], [0, 1]] (diagonal sum), out 1 = all 1
        let w = t(&[1., 1., 0., 1., 0., 1., 1., 1.], &[2, 2, 1, 2]);
        let (dims, v) = one(
            Op::Conv2D {
                stride: 1,
                dilation: 1,
            },
            vec![x, w],
        );
        assert_eq!(dims, [1, 2, 2, 2]);
        // (0,0): diag 1+5 = 6, sum 1+2+4+5 = 12; (0,1): 2+6, 2+3+5+6; (1,0): 4+8, 4+5+7+8; (1,1): 5+9, 5+6+8+9
        assert_eq!(v, [6., 12., 8., 16., 12., 24., 14., 28.]);
    }

    #[test]
    fn conv2d_stride_two_and_two_input_channels() {
        // 1×3×3×2: channel 0 = 1..9, channel 1 = 10×that.
        let data: Vec<f32> = (1..=9).flat_map(|k| [k as f32, 10.0 * k as f32]).collect();
        let x = t(&data, &[1, 3, 3, 2]);
        // 1×1 filter, 2 in, 1 out: 1·c0 + 0.5·c1 = 6k; stride 2 picks (0,0), (0,2), (2,0), (2,2).
        let w = t(&[1.0, 0.5], &[1, 1, 2, 1]);
        let (dims, v) = one(
            Op::Conv2D {
                stride: 2,
                dilation: 1,
            },
            vec![x, w],
        );
        assert_eq!(dims, [1, 2, 2, 1]);
        assert_eq!(v, [6., 18., 42., 54.]);
    }

    #[test]
    fn pads_with_zeros_and_a_constant() {
        let x = t(&[1., 2.], &[1, 2]);
        let p = i(&[0, 0, 1, 2], &[2, 2]);
        assert_eq!(
            one(Op::Pad, vec![x.clone(), p.clone()]),
            (vec![1, 5], vec![0., 1., 2., 0., 0.])
        );
        let c = t(&[f32::NEG_INFINITY], &[]);
        let (dims, v) = one(Op::PadV2, vec![x, p, c]);
        assert_eq!(dims, [1, 5]);
        assert!(v[0] == f32::NEG_INFINITY && v[1] == 1.0 && v[4] == f32::NEG_INFINITY);
    }

    #[test]
    fn transposes_by_permutation() {
        let x = t(&[1., 2., 3., 4., 5., 6.], &[2, 3]);
        assert_eq!(
            one(Op::Transpose, vec![x, i(&[1, 0], &[2])]),
            (vec![3, 2], vec![1., 4., 2., 5., 3., 6.])
        );
    }

    #[test]
    fn max_pool_nhwc_valid() {
        // 1×4×4×1, 3×3 window, stride 2 → 1×1; values 0..15, the window at (0,0) holds max 10.
        let x = t(
            &(0..16).map(|k| k as f32).collect::<Vec<_>>(),
            &[1, 4, 4, 1],
        );
        let (dims, v) = one(
            Op::MaxPool {
                kernel: (3, 3),
                stride: (2, 2),
            },
            vec![x],
        );
        assert_eq!((dims, v), (vec![1, 1, 1, 1], vec![10.]));
    }

    #[test]
    fn leaky_relu_sigmoid_and_add() {
        let x = t(&[-2., 0., 3.], &[3]);
        assert_eq!(
            one(Op::LeakyRelu { alpha: 0.1 }, vec![x.clone()]).1,
            [-0.2, 0., 3.]
        );
        let s = one(Op::Sigmoid, vec![x.clone()]).1;
        assert!((s[0] - 0.119_202_92).abs() < 1e-6 && (s[1] - 0.5).abs() < 1e-7);
        // a [3] + [1] broadcast
        assert_eq!(one(Op::Add, vec![x, t(&[1.], &[1])]).1, [-1., 1., 4.]);
        let v = eval(&Op::Add, vec![i(&[1, 80, -1], &[3]), i(&[0, 0, 0], &[3])]).unwrap();
        assert!(matches!(&v[0], Value::Int { data, .. } if data == &[1, 80, -1]));
    }

    /// Half-pixel bilinear, 1×1×2 → 1×1×4 in width: TensorFlow's
    /// `in = (out + 0.5) / 2 − 0.5` gives −0.25 (clamped to 0), 0.25, 0.75, 1.25 (clamped).
    #[test]
    fn resize_bilinear_half_pixel() {
        let x = t(&[0., 4.], &[1, 1, 2, 1]);
        let (dims, v) = one(
            Op::ResizeBilinear {
                align_corners: false,
            },
            vec![x, i(&[1, 4], &[2])],
        );
        assert_eq!(dims, [1, 1, 4, 1]);
        assert_eq!(v, [0., 1., 3., 4.]);
    }

    #[test]
    fn concat_split_and_reshape() {
        let a = t(&[1., 2.], &[1, 2]);
        let b = t(&[3.], &[1, 1]);
        let c = one(Op::ConcatV2, vec![a, b, i(&[-1], &[])]);
        assert_eq!(c, (vec![1, 3], vec![1., 2., 3.]));
        let x = t(&c.1, &[1, 3]);
        let parts = eval(
            &Op::SplitV { outputs: 2 },
            vec![x.clone(), i(&[1, -1], &[2]), i(&[1], &[])],
        )
        .unwrap();
        assert_eq!(out(&parts[0]), (vec![1, 1], vec![1.]));
        assert_eq!(out(&parts[1]), (vec![1, 2], vec![2., 3.]));
        assert_eq!(one(Op::Reshape, vec![x, i(&[3, -1], &[2])]).0, [3, 1]);
        assert!(
            eval(
                &Op::Reshape,
                vec![t(&[1., 2., 3.], &[3]), i(&[2, -1], &[2])]
            )
            .is_err()
        );
    }

    /// The graph's shape computations: an empty scatter over zeros gives zeros of the shape.
    #[test]
    fn sparse_to_dense_scatters() {
        let empty = eval(
            &Op::SparseToDense,
            vec![i(&[], &[0, 1]), i(&[3], &[1]), i(&[], &[0]), scalar(0)],
        )
        .unwrap();
        assert!(
            matches!(&empty[0], Value::Int { shape, data } if shape == &[3] && data == &[0, 0, 0])
        );
        let set = eval(
            &Op::SparseToDense,
            vec![
                i(&[0, 2], &[2, 1]),
                i(&[3], &[1]),
                i(&[7, 9], &[2]),
                scalar(-1),
            ],
        )
        .unwrap();
        assert!(matches!(&set[0], Value::Int { data, .. } if data == &[7, -1, 9]));
    }

    fn write_model(
        dir: &Path,
        nodes: serde_json::Value,
        weights: serde_json::Value,
        bin: &[u8],
    ) -> PathBuf {
        let model = serde_json::json!({
            "format": "graph-model",
            "modelTopology": {"node": nodes},
            "weightsManifest": [{"paths": ["m.bin"], "weights": weights}],
            "signature": {"outputs": {"y:0": {"name": "y:0"}}}
        });
        let file = dir.join("model.json");
        std::fs::write(&file, model.to_string()).unwrap();
        std::fs::write(dir.join("m.bin"), bin).unwrap();
        file
    }

    fn tiny(dir: &Path, op: &str, bin: &[u8]) -> PathBuf {
        write_model(
            dir,
            serde_json::json!([
                {"name": "x", "op": "Placeholder"},
                {"name": "b", "op": "Const"},
                {"name": "y", "op": op, "input": ["x", "b"]}
            ]),
            serde_json::json!([{"name": "b", "shape": [2], "dtype": "float32",
                                "quantization": {"dtype": "float16", "original_dtype": "float32"}}]),
            bin,
        )
    }

    /// A whole graph through `load` and `run`: y = x + b, b stored as half floats.
    #[test]
    fn a_small_graph_runs() {
        let dir = tempfile::tempdir().unwrap();
        let file = tiny(dir.path(), "AddV2", &[0x00, 0x3c, 0x00, 0xc0]); // 1.0, −2.0
        let g = GraphModel::load(&file).unwrap();
        assert_eq!(g.input_name(), "x");
        let x = Tensor::from_vec(vec![10f32, 20.], 2, &Device::Cpu).unwrap();
        let y = g.run(&x).unwrap();
        assert_eq!(y["y:0"].to_vec1::<f32>().unwrap(), [11., 18.]);
    }

    #[test]
    fn bad_models_are_named() {
        let dir = tempfile::tempdir().unwrap();
        // An op this interpreter does not know: refused by op and node name.
        let file = tiny(dir.path(), "Softplus", &[0, 0x3c, 0, 0xc0]);
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(
            e.contains("model.json") && e.contains("\"y\"") && e.contains("unknown op Softplus"),
            "{e}"
        );
        // A truncated weight file: names the .bin and the byte counts.
        let file = tiny(dir.path(), "AddV2", &[0, 0x3c, 0]);
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(
            e.contains("m.bin")
                && e.contains("truncated")
                && e.contains("holds 3 bytes")
                && e.contains("need 4"),
            "{e}"
        );
        // A constant the manifest does not hold.
        let file = write_model(
            dir.path(),
            serde_json::json!([
                {"name": "x", "op": "Placeholder"},
                {"name": "c", "op": "Const"},
                {"name": "y", "op": "AddV2", "input": ["x", "c"]}
            ]),
            serde_json::json!([]),
            &[],
        );
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(
            e.contains("\"c\"") && e.contains("not in the weights manifest"),
            "{e}"
        );
        // An input naming no node.
        let file = write_model(
            dir.path(),
            serde_json::json!([
                {"name": "x", "op": "Placeholder"},
                {"name": "y", "op": "Identity", "input": ["z"]}
            ]),
            serde_json::json!([]),
            &[],
        );
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(e.contains("\"y\"") && e.contains("names no node"), "{e}");
        // A missing weight file, and a file that is not JSON.
        std::fs::remove_file(dir.path().join("m.bin")).unwrap();
        let file = tiny(dir.path(), "AddV2", &[]);
        std::fs::remove_file(dir.path().join("m.bin")).unwrap();
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(e.contains("m.bin") && e.contains("paths"), "{e}");
        std::fs::write(&file, "{").unwrap();
        let e = GraphModel::load(&file).unwrap_err().to_string();
        assert!(
            e.contains("model.json") && e.contains("not a TF.js graph model"),
            "{e}"
        );
    }
}
