//! The hand-written passes against candle autograd (the reference), and Adam against
//! `candle_nn::AdamW` without weight decay.

use candle_core::{Device, Tensor, Var};
use candle_nn::Optimizer;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wisemove_policy::Activation;

use super::*;

/// The network's parameters as candle `Var`s, `w0, b0, w1, b1, …`.
pub(crate) fn candle_vars(net: &Mlp) -> Vec<Var> {
    let mut out = Vec::new();
    for l in 0..net.num_layers() {
        let (w, b) = net.layer(l);
        let (k, n) = (net.sizes()[l], net.sizes()[l + 1]);
        out.push(Var::from_tensor(&Tensor::from_slice(w, (k, n), &Device::Cpu).unwrap()).unwrap());
        out.push(Var::from_tensor(&Tensor::from_slice(b, n, &Device::Cpu).unwrap()).unwrap());
    }
    out
}

/// The reference forward pass of `net`'s architecture with parameters `vars`.
pub(crate) fn candle_forward(net: &Mlp, vars: &[Var], x: &Tensor) -> Tensor {
    let act = |a: Activation, t: Tensor| match a {
        Activation::Relu => t.relu().unwrap(),
        Activation::Tanh => t.tanh().unwrap(),
        Activation::Identity => t,
    };
    let mut h = x.clone();
    for l in 0..net.num_layers() {
        h = h
            .matmul(vars[2 * l].as_tensor())
            .unwrap()
            .broadcast_add(vars[2 * l + 1].as_tensor())
            .unwrap();
        h = act(net.activation(l), h);
    }
    h
}

/// Flat values of candle tensors, concatenated.
pub(crate) fn flat_all<'a>(ts: impl IntoIterator<Item = &'a Tensor>) -> Vec<f32> {
    ts.into_iter()
        .flat_map(|t| t.flatten_all().unwrap().to_vec1::<f32>().unwrap())
        .collect()
}

/// `|a - b| ≤ tol · max(1, |b|)` elementwise.
pub(crate) fn assert_close(what: &str, a: &[f32], b: &[f32], tol: f32) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * y.abs().max(1.0),
            "{what}[{i}]: {x} vs reference {y}"
        );
    }
}

fn random(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

#[test]
fn same_seed_same_weights_and_forward_matches_by_hand() {
    let make = || {
        Mlp::new(
            &[2, 3, 1],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut ChaCha8Rng::seed_from_u64(4),
        )
        .unwrap()
    };
    let (a, b) = (make(), make());
    assert_eq!(a, b);
    let (w0, b0) = a.layer(0);
    let (w1, b1) = a.layer(1);
    assert!(w0.iter().all(|w| w.abs() <= 1.0 / 2f32.sqrt()));
    let x = [0.3f32, -0.7];
    let mut expect = b1[0];
    for j in 0..3 {
        let h = (x[0] * w0[j] + x[1] * w0[3 + j] + b0[j]).max(0.0);
        expect += h * w1[j];
    }
    let got = a.forward_one(&x).unwrap()[0];
    assert!((got - expect).abs() < 1e-5, "{got} vs {expect}");
    assert!(a.forward_one(&[1.0]).is_err());
    assert!(Mlp::new(
        &[3],
        Activation::Relu,
        Activation::Tanh,
        None,
        &mut ChaCha8Rng::seed_from_u64(0)
    )
    .is_err());
}

#[test]
fn forward_and_all_gradients_equal_candle_autograd() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // wide and narrow layers, both kernels, all activations, odd batch sizes
    for (sizes, hidden, output, rows) in [
        (
            vec![4, 64, 64, 1],
            Activation::Relu,
            Activation::Identity,
            64,
        ),
        (vec![3, 64, 64, 1], Activation::Relu, Activation::Tanh, 17),
        (vec![82, 64, 64, 2], Activation::Relu, Activation::Tanh, 5),
        (vec![4, 16, 2], Activation::Tanh, Activation::Identity, 3),
        (vec![9, 12, 10, 33], Activation::Relu, Activation::Relu, 11),
    ] {
        let net = Mlp::new(&sizes, hidden, output, None, &mut rng).unwrap();
        let (input, out) = (sizes[0], *sizes.last().unwrap());
        let x = random(&mut rng, rows * input);
        let weights = random(&mut rng, rows * out); // loss = Σ weights ⊙ output
        let mut tape = Tape::default();
        let y = net.forward(&x, rows, &mut tape).to_vec();
        let mut grads = vec![0.0; net.params().len()];
        let mut dx = vec![0.0; rows * input];
        net.backward(&mut tape, &weights, Some(&mut grads), Some(&mut dx));

        let vars = candle_vars(&net);
        let xv = Var::from_tensor(&Tensor::from_slice(&x, (rows, input), &Device::Cpu).unwrap())
            .unwrap();
        let yt = candle_forward(&net, &vars, xv.as_tensor());
        let wt = Tensor::from_slice(&weights, (rows, out), &Device::Cpu).unwrap();
        let g = (yt.clone() * wt)
            .unwrap()
            .sum_all()
            .unwrap()
            .backward()
            .unwrap();
        let what = format!("{sizes:?}");
        assert_close(&format!("{what} output"), &y, &flat_all([&yt]), 1e-5);
        let ref_grads = flat_all(vars.iter().map(|v| g.get(v.as_tensor()).unwrap()));
        assert_close(
            &format!("{what} parameter gradients"),
            &grads,
            &ref_grads,
            1e-4,
        );
        assert_close(
            &format!("{what} input gradient"),
            &dx,
            &flat_all([g.get(xv.as_tensor()).unwrap()]),
            1e-4,
        );

        // parameters only / input only give the same numbers
        let mut g2 = vec![0.0; grads.len()];
        net.forward(&x, rows, &mut tape);
        net.backward(&mut tape, &weights, Some(&mut g2), None);
        assert_eq!(g2, grads);
        let mut dx2 = vec![0.0; dx.len()];
        net.forward(&x, rows, &mut tape);
        net.backward(&mut tape, &weights, None, Some(&mut dx2));
        assert_eq!(dx2, dx);
    }
}

#[test]
fn adam_equals_candle_adamw_without_decay_and_clips_the_norm() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let config = AdamConfig {
        lr: 0.01,
        ..Default::default()
    };
    let mut p = random(&mut rng, 40);
    let var = Var::from_tensor(&Tensor::from_slice(&p, 40, &Device::Cpu).unwrap()).unwrap();
    let mut reference = candle_nn::AdamW::new(
        vec![var.clone()],
        candle_nn::ParamsAdamW {
            lr: config.lr as f64,
            beta1: config.beta1 as f64,
            beta2: config.beta2 as f64,
            eps: config.eps as f64,
            weight_decay: 0.0,
        },
    )
    .unwrap();
    let mut adam = Adam::new(40, config);
    for _ in 0..5 {
        let mut g = random(&mut rng, 40);
        // loss = Σ g ⊙ p has gradient g
        let gt = Tensor::from_slice(&g, 40, &Device::Cpu).unwrap();
        let loss = (var.as_tensor() * gt).unwrap().sum_all().unwrap();
        reference.backward_step(&loss).unwrap();
        adam.step(&mut p, &mut g);
        assert_close("adam parameters", &p, &flat_all([var.as_tensor()]), 1e-6);
    }

    let mut clipped = Adam::new(
        3,
        AdamConfig {
            max_grad_norm: Some(1.0),
            ..config
        },
    );
    let mut g = vec![3.0, 4.0, 0.0];
    clipped.step(&mut [0.0; 3], &mut g);
    assert!((grad_norm(&g) - 1.0).abs() < 1e-5, "{g:?}");
    let mut small = vec![0.3, 0.4, 0.0];
    clipped.step(&mut [0.0; 3], &mut small);
    assert_eq!(small, vec![0.3, 0.4, 0.0]);
}

#[test]
fn soft_update_interpolates_and_tau_one_copies() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let online = Mlp::new(
        &[2, 3, 1],
        Activation::Relu,
        Activation::Identity,
        None,
        &mut rng,
    )
    .unwrap();
    let mut target = Mlp::new(
        &[2, 3, 1],
        Activation::Relu,
        Activation::Identity,
        None,
        &mut rng,
    )
    .unwrap();
    let before = target.params().to_vec();
    target.soft_update_from(&online, 0.25);
    for ((a, b), s) in target.params().iter().zip(&before).zip(online.params()) {
        assert!((a - (0.75 * b + 0.25 * s)).abs() < 1e-6);
    }
    target.soft_update_from(&online, 1.0);
    assert_eq!(target.params(), online.params());
}

#[test]
fn the_inference_copy_computes_the_same_outputs() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (sizes, out) in [
        (vec![82, 16, 8, 2], Activation::Tanh),
        (vec![7, 5, 3], Activation::Identity),
        // wider than the inference pass's stack buffers: its heap-buffer path
        (
            vec![wisemove_policy::STACK_WIDTH + 20, 9, 2],
            Activation::Identity,
        ),
    ] {
        let mlp = Mlp::new(&sizes, Activation::Relu, out, None, &mut rng).unwrap();
        let dense = mlp.to_dense();
        assert_eq!(
            (dense.input_len(), dense.output_len()),
            (sizes[0], sizes[sizes.len() - 1])
        );
        assert_eq!(
            (dense.hidden_activation(), dense.output_activation()),
            (Activation::Relu, out)
        );
        for _ in 0..20 {
            let x: Vec<f32> = (0..sizes[0]).map(|_| rng.random_range(-1.0..1.0)).collect();
            let want = mlp.forward_one(&x).unwrap();
            let got = dense.forward(&x);
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
            }
        }
    }
}

#[test]
fn input_gradient_of_some_columns_equals_those_columns_of_the_full_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (sizes, rows, cols) in [
        (vec![84, 64, 64, 1], 64, 82..84),
        (vec![84, 64, 64, 1], 5, 0..84),
        (vec![5, 9, 3], 7, 1..4),
        (vec![20, 13, 2], 3, 0..1),
        (vec![20, 13, 2], 3, 7..7),
    ] {
        let net = Mlp::new(&sizes, Activation::Relu, Activation::Tanh, None, &mut rng).unwrap();
        let x = random(&mut rng, rows * sizes[0]);
        let d_out = random(&mut rng, rows * net.output_len());
        let mut tape = Tape::default();
        net.forward(&x, rows, &mut tape);
        let mut full = vec![0.0; rows * sizes[0]];
        let mut grads = vec![0.0; net.params().len()];
        net.backward(&mut tape, &d_out, Some(&mut grads), Some(&mut full));
        let mut part = vec![f32::NAN; rows * cols.len()];
        let mut grads2 = vec![0.0; net.params().len()];
        net.backward_input_cols(
            &mut tape,
            &d_out,
            Some(&mut grads2),
            Some(&mut part),
            cols.clone(),
        );
        let want: Vec<f32> = full
            .chunks_exact(sizes[0])
            .flat_map(|r| r[cols.clone()].to_vec())
            .collect();
        assert_eq!(part, want, "{sizes:?} {cols:?}");
        assert_eq!(grads2, grads);
    }
}

#[test]
fn the_wide_relu_equals_the_policys_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut xs: Vec<f32> = vec![-0.0, 0.0, f32::NAN, -f32::NAN, f32::INFINITY, -1e-40, 1e-40];
    xs.extend(random(&mut rng, 61));
    for act in [Activation::Relu, Activation::Tanh, Activation::Identity] {
        let mut want = xs.clone();
        act.apply(&mut want);
        let mut got = xs.clone();
        activate(act, &mut got);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got), bits(&want), "{act:?}");
    }
}
