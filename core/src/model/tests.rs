//! Model tests: the prefix cache is exact, the shared prefix gives the same
//! gradients, attention maps are proper distributions, gradients match finite
//! differences, init is seeded, and checkpoints refuse every kind of bad file.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Gradients;
use burn::tensor::{Device, Tensor, TensorData};
use rand::RngExt;

use super::checkpoint::{Checkpoint, CheckpointError, CheckpointHeader, FORMAT_VERSION, MAX_BYTES};
use super::policy::{StepInput, gaussian_log_prob, tensor2};
use super::*;

fn device() -> Device {
    Device::flex()
}

fn host(t: Tensor<1>) -> Vec<f32> {
    t.into_data().iter::<f32>().collect()
}

fn host2(t: Tensor<2>) -> Vec<f32> {
    t.into_data().iter::<f32>().collect()
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

struct Sample {
    plans: Vec<Vec<Vec<f32>>>,
    plan_of: Vec<usize>,
    frames: Vec<f32>,
    mask: Vec<bool>,
    actions: Vec<f32>,
}

/// Ragged plans (lengths 3, 11 and max_len), N samples spread over them, some older frames masked.
fn sample(cfg: &ModelConfig, n: usize, seed: u64) -> Sample {
    let mut rng = crate::rng(seed);
    let lens = [3, 11, cfg.max_len];
    let plans = lens
        .iter()
        .map(|&l| (0..l).map(|_| (0..cfg.plan_dim).map(|_| rng.random_range(-1.0..1.0f32)).collect()).collect())
        .collect();
    let plan_of = (0..n).map(|i| (i * 7 + 1) % lens.len()).collect();
    let frames = (0..n * cfg.k * cfg.frame_dim()).map(|_| rng.random_range(-1.0..1.0f32)).collect();
    let mask = (0..n * cfg.k).map(|i| i % cfg.k == cfg.k - 1 || rng.random_bool(0.6)).collect();
    let actions = (0..n * cfg.act_dim).map(|_| rng.random_range(-1.0..1.0f32)).collect();
    Sample { plans, plan_of, frames, mask, actions }
}

fn plan_batch(s: &Sample, pad_to: usize, device: &Device) -> PlanBatch {
    let refs: Vec<&[Vec<f32>]> = s.plans.iter().map(|p| p.as_slice()).collect();
    PlanBatch::new(&refs, pad_to, device)
}

fn input(s: &Sample, cfg: &ModelConfig, device: &Device) -> StepInput {
    StepInput {
        frames: FrameBatch::new(s.frames.clone(), s.mask.clone(), s.plan_of.clone(), cfg.k, device),
        flat: None,
    }
}

#[test]
fn cached_and_uncached_agree() {
    for cfg in [ModelConfig::box_pusher(Arch::Gpt2), ModelConfig::couch(Arch::Gpt2)] {
        let d = device();
        let net = ActorCritic::new(&cfg, 5, &d);
        let s = sample(&cfg, 9, 1);
        let inp = input(&s, &cfg, &d);
        // Cached: ragged plans padded only to the longest; uncached: padded to max_len like the reference.
        let cached = net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &inp, false);
        let full = net.forward_full(&plan_batch(&s, cfg.max_len, &d), &inp, false).unwrap();
        let actions = tensor2(s.actions.clone(), 9, cfg.act_dim, &d);
        let lp_c = host(net.log_prob(cached.mean.clone(), actions.clone()));
        let lp_f = host(net.log_prob(full.mean.clone(), actions));
        assert!(max_diff(&host2(cached.mean), &host2(full.mean)) < 1e-5);
        assert!(max_diff(&host(cached.value), &host(full.value)) < 1e-5);
        assert!(max_diff(&lp_c, &lp_f) < 1e-5);
    }
}

#[test]
fn replanning_one_env_leaves_the_others_cache_alone() {
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    let d = device();
    let net = ActorCritic::new(&cfg, 2, &d);
    let mut s = sample(&cfg, 3, 4);
    s.plan_of = vec![0, 1, 2];
    let before = net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &input(&s, &cfg, &d), false);
    // Env 1 re-plans: only its plan changes.
    s.plans[1] = s.plans[1][..5].to_vec();
    let after = net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &input(&s, &cfg, &d), false);
    let (b, a) = (host2(before.mean), host2(after.mean));
    assert!(max_diff(&b[..2], &a[..2]) < 1e-6 && max_diff(&b[4..], &a[4..]) < 1e-6);
    assert!(max_diff(&b[2..4], &a[2..4]) > 1e-6);
}

/// Collects every parameter's gradient, in visiting order.
struct GradCollector<'a> {
    grads: &'a Gradients,
    out: Vec<Vec<f32>>,
}

impl ModuleVisitor for GradCollector<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let g = param.val().grad(self.grads).map(|g| g.into_data().iter::<f32>().collect()).unwrap_or_default();
        self.out.push(g);
    }
}

fn ppo_like_loss(net: &ActorCritic, out: PolicyOutput, actions: Tensor<2>) -> Tensor<1> {
    let logp = net.log_prob(out.mean, actions);
    let n = logp.dims()[0] as f32;
    (logp.sum().neg() + out.value.powi_scalar(2).sum()).div_scalar(n)
}

#[test]
fn shared_prefix_matches_the_unshared_path_in_loss_and_gradients() {
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    let d = device().autodiff();
    let s = sample(&cfg, 12, 8);
    let grads_of = |shared: bool| {
        let net = ActorCritic::new(&cfg, 3, &d);
        let inp = input(&s, &cfg, &d);
        let out = if shared {
            net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &inp, false)
        } else {
            net.forward_full(&plan_batch(&s, cfg.max_len, &d), &inp, false).unwrap()
        };
        let loss = ppo_like_loss(&net, out, tensor2(s.actions.clone(), 12, cfg.act_dim, &d));
        let value = host(loss.clone().inner())[0];
        let grads = loss.backward();
        let mut c = GradCollector { grads: &grads, out: Vec::new() };
        net.visit(&mut c);
        (value, c.out)
    };
    let (l_shared, g_shared) = grads_of(true);
    let (l_full, g_full) = grads_of(false);
    assert!((l_shared - l_full).abs() < 1e-4, "{l_shared} vs {l_full}");
    assert_eq!(g_shared.len(), g_full.len());
    let nonzero = g_shared.iter().filter(|g| g.iter().any(|v| *v != 0.0)).count();
    assert!(nonzero > g_shared.len() / 2, "gradients reach most parameters");
    for (i, (a, b)) in g_shared.iter().zip(&g_full).enumerate() {
        assert!(max_diff(a, b) < 1e-4, "parameter {i}: {}", max_diff(a, b));
    }
}

#[test]
fn attention_rows_are_distributions_with_exact_zeros_on_masked_keys() {
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    let d = device();
    let net = ActorCritic::new(&cfg, 1, &d);
    let s = sample(&cfg, 6, 2);
    let pb = plan_batch(&s, 0, &d);
    for maps in [
        net.forward(&net.prefill(&pb), &input(&s, &cfg, &d), true).attention.unwrap(),
        net.forward_full(&plan_batch(&s, cfg.max_len, &d), &input(&s, &cfg, &d), true).unwrap().attention.unwrap(),
    ] {
        assert_eq!(maps.len(), cfg.layers);
        for layer in maps {
            let [n, h, t] = layer.dims();
            let pad = t - cfg.k;
            let w: Vec<f32> = layer.into_data().iter::<f32>().collect();
            for smp in 0..n {
                let len = s.plans[s.plan_of[smp]].len();
                for head in 0..h {
                    let row = &w[(smp * h + head) * t..(smp * h + head + 1) * t];
                    assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                    for (j, v) in row.iter().enumerate() {
                        let valid = if j < pad { j < len } else { s.mask[smp * cfg.k + j - pad] };
                        if !valid {
                            assert_eq!(*v, 0.0, "masked key {j} of sample {smp}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn gaussian_log_prob_matches_finite_differences() {
    let d = device().autodiff();
    let (mu, ls, x) = (vec![0.1f32, -0.4, 0.3, 0.8], vec![-0.5f32, 0.2], vec![0.5f32, -0.1, -0.2, 0.9]);
    let f = |mu: &[f32], ls: &[f32]| -> f32 {
        let m = tensor2(mu.to_vec(), 2, 2, &device());
        let s = Tensor::<1>::from_data(TensorData::new(ls.to_vec(), [2]), &device());
        host(gaussian_log_prob(m, s, tensor2(x.clone(), 2, 2, &device())).sum())[0]
    };
    // Hand check of one row: Σ -½z² - log σ - ½ log 2π.
    let by_hand: f32 = (0..2)
        .map(|a| {
            let z = (x[a] - mu[a]) / ls[a].exp();
            -0.5 * z * z - ls[a] - 0.5 * (2.0 * std::f32::consts::PI).ln()
        })
        .sum();
    let row0 = host(gaussian_log_prob(
        tensor2(mu.clone(), 2, 2, &device()),
        Tensor::from_data(TensorData::new(ls.clone(), [2]), &device()),
        tensor2(x.clone(), 2, 2, &device()),
    ))[0];
    assert!((row0 - by_hand).abs() < 1e-5);
    let m = tensor2(mu.clone(), 2, 2, &d).require_grad();
    let s = Tensor::<1>::from_data(TensorData::new(ls.clone(), [2]), &d).require_grad();
    let grads = gaussian_log_prob(m.clone(), s.clone(), tensor2(x.clone(), 2, 2, &d)).sum().backward();
    let gm: Vec<f32> = m.grad(&grads).unwrap().into_data().iter::<f32>().collect();
    let gs: Vec<f32> = s.grad(&grads).unwrap().into_data().iter::<f32>().collect();
    let h = 1e-2;
    for i in 0..4 {
        let (mut up, mut dn) = (mu.clone(), mu.clone());
        up[i] += h;
        dn[i] -= h;
        let fd = (f(&up, &ls) - f(&dn, &ls)) / (2.0 * h);
        assert!((fd - gm[i]).abs() < 2e-3, "d/dmu[{i}]: {fd} vs {}", gm[i]);
    }
    for i in 0..2 {
        let (mut up, mut dn) = (ls.clone(), ls.clone());
        up[i] += h;
        dn[i] -= h;
        let fd = (f(&mu, &up) - f(&mu, &dn)) / (2.0 * h);
        assert!((fd - gs[i]).abs() < 2e-3, "d/dlog_std[{i}]: {fd} vs {}", gs[i]);
    }
}

#[test]
fn masked_attention_matches_finite_differences() {
    // d(loss)/d(plan token values) through the cached path, against central differences.
    let mut cfg = ModelConfig::box_pusher(Arch::Gpt2);
    cfg.layers = 1;
    let s = sample(&cfg, 4, 6);
    let loss_at = |plans: &[Vec<Vec<f32>>], d: &Device| {
        let net = ActorCritic::new(&cfg, 9, d);
        let refs: Vec<&[Vec<f32>]> = plans.iter().map(|p| p.as_slice()).collect();
        let pb = PlanBatch::new(&refs, 0, d);
        let out = net.forward(&net.prefill(&pb), &input(&s, &cfg, d), false);
        (out.mean.sum() + out.value.sum(), pb)
    };
    let d = device().autodiff();
    let refs: Vec<&[Vec<f32>]> = s.plans.iter().map(|p| p.as_slice()).collect();
    let mut pb = PlanBatch::new(&refs, 0, &d);
    pb.values = pb.values.require_grad();
    let net = ActorCritic::new(&cfg, 9, &d);
    let out = net.forward(&net.prefill(&pb), &input(&s, &cfg, &d), false);
    let grads = (out.mean.sum() + out.value.sum()).backward();
    let g: Vec<f32> = pb.values.grad(&grads).unwrap().into_data().iter::<f32>().collect();
    let l = pb.max_len();
    let h = 1e-2;
    // Probe a few valid coordinates of plan 1, and one padded coordinate (gradient exactly 0).
    for (i, c) in [(0usize, 0usize), (4, 2), (10, 3)] {
        let (mut up, mut dn) = (s.plans.clone(), s.plans.clone());
        up[1][i][c] += h;
        dn[1][i][c] -= h;
        let fu: f32 = host(loss_at(&up, &device()).0.reshape([1]))[0];
        let fdn: f32 = host(loss_at(&dn, &device()).0.reshape([1]))[0];
        let fd = (fu - fdn) / (2.0 * h);
        let an = g[(l + i) * cfg.plan_dim + c];
        assert!((fd - an).abs() < 5e-3 + 1e-2 * an.abs(), "token {i} dim {c}: {fd} vs {an}");
    }
    // Plan 0 has 3 tokens: its padded slot 5 never influences anything.
    assert_eq!(g[5 * cfg.plan_dim], 0.0);
}

/// Reads every weight, in visiting order.
#[derive(Default)]
struct Weights(Vec<Vec<f32>>);

impl ModuleVisitor for Weights {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.0.push(param.val().into_data().iter::<f32>().collect());
    }
}

fn weights(net: &ActorCritic) -> Vec<Vec<f32>> {
    let mut w = Weights::default();
    net.visit(&mut w);
    w.0
}

#[test]
fn seeded_init_is_reproducible() {
    for arch in [Arch::Gpt2, Arch::Lstm, Arch::Gc, Arch::Sgc] {
        let cfg = ModelConfig::box_pusher(arch);
        let a = weights(&ActorCritic::new(&cfg, 42, &device()));
        assert_eq!(a, weights(&ActorCritic::new(&cfg, 42, &device())), "{arch:?}");
        assert_ne!(a, weights(&ActorCritic::new(&cfg, 43, &device())), "{arch:?}");
    }
    // log_std starts at -0.5.
    let net = ActorCritic::new(&ModelConfig::box_pusher(Arch::Gpt2), 1, &device());
    assert_eq!(host(net.log_std()), vec![-0.5, -0.5]);
}

#[test]
fn baselines_run_behind_the_same_interface() {
    let d = device();
    for arch in [Arch::Lstm, Arch::Gc, Arch::Sgc] {
        let cfg = ModelConfig::box_pusher(arch);
        let net = ActorCritic::new(&cfg, 1, &d);
        let s = sample(&cfg, 5, 3);
        let mut inp = input(&s, &cfg, &d);
        inp.flat = Some(tensor2(vec![0.1; 5 * cfg.flat_dim], 5, cfg.flat_dim, &d));
        let out = net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &inp, false);
        assert_eq!(out.mean.dims(), [5, cfg.act_dim]);
        assert_eq!(out.value.dims(), [5]);
        assert!(host2(out.mean).iter().all(|m| m.abs() < 1.0));
    }
}

#[test]
fn lstm_cache_does_not_depend_on_the_batch() {
    let cfg = ModelConfig::box_pusher(Arch::Lstm);
    let d = device();
    let net = ActorCritic::new(&cfg, 4, &d);
    let s = sample(&cfg, 6, 5);
    let batched = host2(net.forward(&net.prefill(&plan_batch(&s, 0, &d)), &input(&s, &cfg, &d), false).mean);
    // Each sample alone, with only its own plan cached.
    for (i, &p) in s.plan_of.iter().enumerate() {
        let one = Sample {
            plans: vec![s.plans[p].clone()],
            plan_of: vec![0],
            frames: s.frames[i * cfg.k * cfg.frame_dim()..(i + 1) * cfg.k * cfg.frame_dim()].to_vec(),
            mask: s.mask[i * cfg.k..(i + 1) * cfg.k].to_vec(),
            actions: vec![],
        };
        let alone = host2(net.forward(&net.prefill(&plan_batch(&one, 0, &d)), &input(&one, &cfg, &d), false).mean);
        assert!(max_diff(&alone, &batched[i * 2..i * 2 + 2]) < 1e-5);
    }
}

fn header(cfg: &ModelConfig) -> CheckpointHeader {
    CheckpointHeader {
        format_version: FORMAT_VERSION,
        model: cfg.clone(),
        task: "box-pusher".into(),
        obs_names: vec!["agent_x".into(), "agent_y".into(), "box_x".into(), "box_y".into()],
        plan_layout: vec!["agent_x".into(), "agent_y".into(), "box_x".into(), "box_y".into()],
        dynamics: Default::default(),
        world_half: None,
        substeps: None,
        extra: serde_json::json!({"epoch": 3}),
    }
}

/// Rewrites the JSON header inside safetensors bytes (the tensors stay as they are).
fn with_header(bytes: &[u8], edit: impl Fn(&mut serde_json::Value)) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut outer: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let mut inner: serde_json::Value = serde_json::from_str(outer["__metadata__"]["tr2"].as_str().unwrap()).unwrap();
    edit(&mut inner);
    outer["__metadata__"]["tr2"] = serde_json::Value::String(inner.to_string());
    let mut head = serde_json::to_vec(&outer).unwrap();
    while !(8 + head.len()).is_multiple_of(8) {
        head.push(b' ');
    }
    let mut out = (head.len() as u64).to_le_bytes().to_vec();
    out.extend(head);
    out.extend(&bytes[8 + n..]);
    out
}

#[test]
fn checkpoints_round_trip_through_files_and_bytes() {
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    let d = device();
    // A physics rate travels with the policy (Block Stacking's sub-steps; Box Pusher's fields are
    // covered by the player's test).
    let ck = Checkpoint {
        header: CheckpointHeader { substeps: Some(5), ..header(&cfg) },
        net: ActorCritic::new(&cfg, 7, &d),
    };
    let dir = std::env::temp_dir().join(format!("tr2-ck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("policy.safetensors");
    ck.save(&path).unwrap();
    let back = Checkpoint::load(&path, &d).unwrap();
    assert_eq!(back.header, ck.header);
    assert_eq!(back.header.physics().substeps, Some(5));
    assert_eq!(weights(&back.net), weights(&ck.net));
    let from_bytes = Checkpoint::from_bytes(&std::fs::read(&path).unwrap(), &d).unwrap();
    assert_eq!(weights(&from_bytes.net), weights(&ck.net));
    // No temp file is left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    let names = ["agent_x", "agent_y", "box_x", "box_y"];
    back.check_layout(&names, &names, 2).unwrap();
    assert!(matches!(back.check_layout(&names[..3], &names, 2), Err(CheckpointError::Layout(_))));
    // The header alone reads from the file's first bytes, and a file cut inside it is refused.
    assert_eq!(checkpoint::read_header_file(&path).unwrap(), ck.header);
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.safetensors");
    std::fs::write(&cut, &bytes[..40]).unwrap();
    assert!(matches!(checkpoint::read_header_file(&cut), Err(CheckpointError::Corrupt(_))));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_checkpoints_are_refused_with_typed_errors() {
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    let d = device();
    let bytes = Checkpoint { header: header(&cfg), net: ActorCritic::new(&cfg, 7, &d) }.to_bytes().unwrap();
    let load = |b: &[u8]| Checkpoint::from_bytes(b, &d).expect_err("must be refused");
    for cut in [0, 5, 100, bytes.len() / 2, bytes.len() - 1] {
        assert!(matches!(load(&bytes[..cut]), CheckpointError::Corrupt(_)), "truncated at {cut}");
    }
    let mut flipped = bytes.clone();
    flipped[3] ^= 0xff;
    assert!(matches!(load(&flipped), CheckpointError::Corrupt(_)));
    assert!(matches!(
        load(&with_header(&bytes, |h| h["format_version"] = 99.into())),
        CheckpointError::Version { found: 99 }
    ));
    assert!(matches!(
        load(&with_header(&bytes, |h| h["obs_names"] = serde_json::json!(["x"]))),
        CheckpointError::Layout(_)
    ));
    assert!(matches!(load(&with_header(&bytes, |h| h["model"]["heads"] = 3.into())), CheckpointError::Layout(_)));
    // A header that claims a huge model is refused before anything is allocated for it.
    let huge = with_header(&bytes, |h| {
        h["model"]["embed"] = (1u64 << 20).into();
        h["model"]["heads"] = 1.into();
    });
    assert!(matches!(load(&huge), CheckpointError::Layout(m) if m.contains("parameters")));
    // Wrong shapes: the header claims a wider model than the weights.
    assert!(matches!(load(&with_header(&bytes, |h| h["model"]["embed"] = 64.into())), CheckpointError::Tensors(_)));
    // Missing tensors: the header wants timestep embeddings the file lacks, and vice versa.
    let plain = {
        let c = ModelConfig { timestep_embeddings: false, ..cfg.clone() };
        Checkpoint { header: header(&c), net: ActorCritic::new(&c, 7, &d) }.to_bytes().unwrap()
    };
    assert!(
        matches!(load(&with_header(&plain, |h| h["model"]["timestep_embeddings"] = true.into())), CheckpointError::Tensors(m) if m.contains("missing"))
    );
    assert!(
        matches!(load(&with_header(&bytes, |h| h["model"]["timestep_embeddings"] = false.into())), CheckpointError::Tensors(m) if m.contains("unexpected"))
    );
    // Non-finite weights.
    struct Poison;
    impl ModuleMapper for Poison {
        fn map_float<const D: usize>(&mut self, p: Param<Tensor<D>>) -> Param<Tensor<D>> {
            let id = p.id;
            Param::initialized(id, p.val().mul_scalar(f32::NAN))
        }
    }
    let poisoned =
        Checkpoint { header: header(&cfg), net: ActorCritic::new(&cfg, 7, &d).map(&mut Poison) }.to_bytes().unwrap();
    assert!(matches!(load(&poisoned), CheckpointError::NonFinite(_)));
    // Too large, from bytes and from a file.
    assert!(matches!(load(&vec![0u8; MAX_BYTES + 1]), CheckpointError::TooLarge { .. }));
    let path = std::env::temp_dir().join(format!("tr2-big-{}.safetensors", std::process::id()));
    std::fs::File::create(&path).unwrap().set_len(MAX_BYTES as u64 + 1).unwrap();
    assert!(matches!(Checkpoint::load(&path, &d), Err(CheckpointError::TooLarge { .. })));
    std::fs::remove_file(&path).ok();
    assert!(matches!(Checkpoint::load(std::path::Path::new("/nonexistent/x"), &d), Err(CheckpointError::Io(_))));
}

fn box_pusher_norm() -> InputNorm {
    InputNorm {
        plan_shift: vec![0.1, -0.2, 0.3, 0.0],
        plan_scale: vec![0.5, 2.0, 0.05, 1.0],
        frame_shift: vec![0.0, 0.4, -0.1, 0.2],
        frame_scale: vec![0.1, 0.1, 3.0, 0.25],
    }
}

/// A model with an input map sees exactly what the same weights see on inputs mapped beforehand.
#[test]
fn an_input_norm_is_the_affine_map_of_the_inputs() {
    for arch in [Arch::Gpt2, Arch::Lstm] {
        let raw_cfg = ModelConfig::box_pusher(arch);
        let norm = box_pusher_norm();
        let cfg = ModelConfig { input_norm: Some(norm.clone()), ..raw_cfg.clone() };
        let d = device();
        let (with_norm, raw) = (ActorCritic::new(&cfg, 9, &d), ActorCritic::new(&raw_cfg, 9, &d));
        let s = sample(&cfg, 6, 3);
        let map = |x: &[f32], shift: &[f32], scale: &[f32]| -> Vec<f32> {
            x.iter().enumerate().map(|(i, v)| (v - shift[i % shift.len()]) / scale[i % scale.len()]).collect()
        };
        let mapped = Sample {
            plans: s
                .plans
                .iter()
                .map(|p| p.iter().map(|t| map(t, &norm.plan_shift, &norm.plan_scale)).collect())
                .collect(),
            frames: map(&s.frames, &norm.frame_shift, &norm.frame_scale),
            plan_of: s.plan_of.clone(),
            mask: s.mask.clone(),
            actions: s.actions.clone(),
        };
        let a = with_norm.forward(&with_norm.prefill(&plan_batch(&s, 0, &d)), &input(&s, &cfg, &d), false);
        let b = raw.forward(&raw.prefill(&plan_batch(&mapped, 0, &d)), &input(&mapped, &raw_cfg, &d), false);
        let (dm, dv) = (max_diff(&host2(a.mean.clone()), &host2(b.mean)), max_diff(&host(a.value), &host(b.value)));
        assert!(dm < 1e-5 && dv < 1e-4, "{arch:?}: mean {dm}, value {dv}");
        // And it is not a no-op.
        let c = raw.forward(&raw.prefill(&plan_batch(&s, 0, &d)), &input(&s, &raw_cfg, &d), false);
        assert!(max_diff(&host2(a.mean), &host2(c.mean)) > 1e-4, "{arch:?}");
    }
}

#[test]
fn an_input_norm_travels_in_the_checkpoint_and_bad_ones_are_named() {
    let cfg = ModelConfig { input_norm: Some(box_pusher_norm()), ..ModelConfig::box_pusher(Arch::Gpt2) };
    cfg.validate().unwrap();
    let d = device();
    let ck = Checkpoint { header: header(&cfg), net: ActorCritic::new(&cfg, 7, &d) };
    let back = Checkpoint::from_bytes(&ck.to_bytes().unwrap(), &d).unwrap();
    assert_eq!(back.header.model.input_norm, cfg.input_norm);
    let short = InputNorm { frame_scale: vec![1.0; 3], ..box_pusher_norm() };
    let e = ModelConfig { input_norm: Some(short), ..cfg.clone() }.validate().unwrap_err();
    assert!(e.contains("model.input_norm.frame_scale has 3 values"), "{e}");
    let zero = InputNorm { plan_scale: vec![1.0, 0.0, 1.0, 1.0], ..box_pusher_norm() };
    assert!(ModelConfig { input_norm: Some(zero), ..cfg }.validate().unwrap_err().contains("scales must be > 0"));
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(128))]
    /// Random bytes, and a real checkpoint cut or with one byte changed anywhere, load or fail
    /// with a typed error; the loader never panics.
    #[test]
    fn the_loader_never_panics(noise in proptest::collection::vec(proptest::num::u8::ANY, 0..2048), at in 0usize..1 << 20, byte in proptest::num::u8::ANY) {
        let d = device();
        let _ = Checkpoint::from_bytes(&noise, &d);
        let cfg = ModelConfig::box_pusher(Arch::Gc);
        let good = Checkpoint { header: header(&cfg), net: ActorCritic::new(&cfg, 1, &d) }.to_bytes().unwrap();
        proptest::prop_assert!(Checkpoint::from_bytes(&good, &d).is_ok());
        let mut flipped = good.clone();
        let i = at % good.len();
        flipped[i] ^= byte.max(1);
        let _ = Checkpoint::from_bytes(&flipped, &d);
        let _ = Checkpoint::from_bytes(&good[..i], &d);
    }
}

#[test]
fn gelu_new_is_the_tanh_form_and_close_to_the_exact_gelu() {
    use burn::tensor::activation::gelu;
    let device = Device::flex();
    let xs: Vec<f32> = (-600..=600).map(|i| i as f32 / 100.0).collect();
    let t = Tensor::<1>::from_data(TensorData::new(xs.clone(), [xs.len()]), &device);
    let new: Vec<f32> = super::gpt2::gelu_new(t.clone()).into_data().iter::<f32>().collect();
    let erf: Vec<f32> = gelu(t).into_data().iter::<f32>().collect();
    for ((x, n), e) in xs.iter().zip(&new).zip(&erf) {
        let tanh_form = 0.5 * x * (1.0 + ((2.0 / std::f32::consts::PI).sqrt() * (x + 0.044715 * x * x * x)).tanh());
        assert!((n - tanh_form).abs() < 1e-5, "x = {x}: {n} vs {tanh_form}");
        assert!((n - e).abs() < 1e-3, "x = {x}: gelu_new {n}, exact {e}");
    }
    // Configs and headers without the field mean the exact form, and leave it out when writing.
    let cfg = ModelConfig::box_pusher(Arch::Gpt2);
    assert_eq!(cfg.activation, Activation::GeluErf);
    assert!(!serde_json::to_string(&cfg).unwrap().contains("activation"));
    let new_cfg = ModelConfig { activation: Activation::GeluNew, ..cfg };
    let text = serde_json::to_string(&new_cfg).unwrap();
    assert!(text.contains("\"activation\":\"gelu_new\""), "{text}");
    assert_eq!(serde_json::from_str::<ModelConfig>(&text).unwrap(), new_cfg);
}

/// The Rust forward against an independent one: `core/tests/fixtures/gpt2_reference_forward.json`
/// holds action means that a numpy implementation of the reference's TR²-GPT2
/// (`docs/experiments/gpt2-reference-forward/ref_forward.py`, which also writes the fixture)
/// computed from a shipped checkpoint's weights, with the older frame valid and masked.
#[test]
fn the_actor_matches_an_independent_forward_of_the_reference_architecture() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("tests/fixtures/gpt2_reference_forward.json")).unwrap(),
    )
    .unwrap();
    let d = device();
    let ck = Checkpoint::load(&root.join("..").join(fixture["checkpoint"].as_str().unwrap()), &d).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
    };
    let plan: Vec<Vec<f32>> = fixture["plan"].as_array().unwrap().iter().map(floats).collect();
    let cases = fixture["cases"].as_array().unwrap();
    let frames: Vec<f32> = cases.iter().flat_map(|c| c["frames"].as_array().unwrap().iter().flat_map(floats)).collect();
    let mask: Vec<bool> =
        cases.iter().flat_map(|c| c["valid"].as_array().unwrap().iter().map(|v| v.as_bool().unwrap())).collect();
    let n = cases.len();
    let plans = PlanBatch::new(&[plan.as_slice()], 0, &d);
    let input = StepInput { frames: FrameBatch::new(frames, mask, vec![0; n], ck.header.model.k, &d), flat: None };
    let cached = ck.net.actor_mean(&plans, &input).into_data().try_to_vec::<f32>().unwrap();
    let full = ck.net.forward_full(&plans, &input, false).unwrap().mean.into_data().try_to_vec::<f32>().unwrap();
    let expected: Vec<f32> = cases.iter().flat_map(|c| floats(&c["mean"])).collect();
    for (i, e) in expected.iter().enumerate() {
        assert!((cached[i] - e).abs() < 1e-5, "case {}: {} against {e}", i / 2, cached[i]);
        assert!((full[i] - e).abs() < 1e-5, "case {} (uncached): {} against {e}", i / 2, full[i]);
    }
    // The masked older frame changes the answer, so the cases test the mask too.
    assert!(expected.chunks(4).any(|c| (c[0] - c[2]).abs() > 1e-3));
}
