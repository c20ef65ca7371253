//! Adam written in tch tensors, so that its state can go into a checkpoint.
//!
//! tch 0.10.3 wraps libtorch's C++ optimiser and exposes neither its moment estimates nor its
//! step counts, so an optimiser built with `nn::Adam` cannot be resumed exactly. This one keeps
//! `m`, `v` and the step count per variable (keyed by the `VarStore` name) and follows
//! PyTorch 1.13's `torch.optim.Adam` update (no weight decay, no amsgrad):
//!
//! ```text
//! m ← β1·m + (1−β1)·g            v ← β2·v + (1−β2)·g²          t ← t + 1
//! p ← p − lr/(1−β1ᵗ) · m / (√v / √(1−β2ᵗ) + ε)
//! ```
//!
//! [`Adam::clip_grad_norm`] is PyTorch's `clip_grad_norm_` (the global L2 norm over every
//! gradient, scaled by `max / (norm + 1e-6)` when that is below 1), i.e. what tch's
//! `backward_step_clip_norm` does before its step.

use std::collections::BTreeMap;
use tch::{nn::VarStore, Kind, Tensor};

/// The variables whose optimiser state a checkpoint lacks, or holds in the wrong shape.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("optimiser state missing or misshapen for {}", .0.join(", "))]
pub struct MissingState(pub Vec<String>);

/// Adam's hyper-parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Added to the denominator.
    pub eps: f64,
}

/// Per-variable state.
#[derive(Debug)]
struct Slot {
    param: Tensor,
    m: Tensor,
    v: Tensor,
    step: i64,
}

/// Adam over the trainable variables of a `VarStore`, in name order.
#[derive(Debug)]
pub struct Adam {
    cfg: AdamConfig,
    slots: BTreeMap<String, Slot>,
}

impl Adam {
    /// Tracks every trainable variable of `vs` with zero moments.
    pub fn new(vs: &VarStore, cfg: AdamConfig) -> Adam {
        let slots = vs
            .variables()
            .into_iter()
            .filter(|(_, t)| t.requires_grad())
            .map(|(name, param)| {
                let m = param.zeros_like();
                let v = param.zeros_like();
                (
                    name,
                    Slot {
                        param,
                        m,
                        v,
                        step: 0,
                    },
                )
            })
            .collect();
        Adam { cfg, slots }
    }

    /// Sets every gradient to zero.
    pub fn zero_grad(&mut self) {
        for s in self.slots.values_mut() {
            s.param.zero_grad();
        }
    }

    /// Scales the gradients so their global L2 norm is at most `max`; returns the norm
    /// before clipping.
    pub fn clip_grad_norm(&self, max: f64) -> f64 {
        tch::no_grad(|| {
            let norms: Vec<Tensor> = self
                .slots
                .values()
                .map(|s| s.param.grad())
                .filter(Tensor::defined)
                .map(|g| g.norm())
                .collect();
            if norms.is_empty() {
                return 0.0;
            }
            let total = f64::from(Tensor::stack(&norms, 0).norm());
            let coef = max / (total + 1e-6);
            if coef < 1.0 {
                for s in self.slots.values() {
                    let mut g = s.param.grad();
                    if g.defined() {
                        let _ = g.g_mul_scalar_(coef);
                    }
                }
            }
            total
        })
    }

    /// One Adam step on every variable that has a gradient.
    pub fn step(&mut self) {
        self.step_scaled(|_| 1.0);
    }

    /// Sets the gradients of the variables `frozen` names to zero (so that clipping sees
    /// only the others).
    pub fn zero_grad_where(&mut self, frozen: impl Fn(&str) -> bool) {
        for (name, s) in &mut self.slots {
            if frozen(name) {
                s.param.zero_grad();
            }
        }
    }

    /// One Adam step with the learning rate of variable `name` multiplied by `scale(name)`;
    /// a variable whose scale is 0 is left alone entirely (its moments and step count too),
    /// as a frozen parameter group in PyTorch.
    pub fn step_scaled(&mut self, scale: impl Fn(&str) -> f64) {
        let AdamConfig {
            lr,
            beta1,
            beta2,
            eps,
        } = self.cfg;
        tch::no_grad(|| {
            for (name, s) in self.slots.iter_mut() {
                let g = s.param.grad();
                let f = scale(name);
                if !g.defined() || f == 0.0 {
                    continue;
                }
                let lr = lr * f;
                s.step += 1;
                s.m *= beta1;
                s.m += &g * (1.0 - beta1);
                s.v *= beta2;
                s.v += &g * &g * (1.0 - beta2);
                let bc1 = 1.0 - beta1.powi(s.step as i32);
                let bc2 = 1.0 - beta2.powi(s.step as i32);
                let denom = s.v.sqrt() / bc2.sqrt() + eps;
                s.param -= &s.m / denom * (lr / bc1);
            }
        });
    }

    /// The state as named tensors: `m.<var>`, `v.<var>` and `step.<var>` (a scalar `i64`).
    pub fn state(&self) -> Vec<(String, Tensor)> {
        let mut out = Vec::with_capacity(3 * self.slots.len());
        for (name, s) in &self.slots {
            out.push((format!("m.{name}"), s.m.shallow_clone()));
            out.push((format!("v.{name}"), s.v.shallow_clone()));
            out.push((format!("step.{name}"), Tensor::from(s.step)));
        }
        out
    }

    /// Restores [`Adam::state`] output.
    ///
    /// # Errors
    /// [`MissingState`]: the variables whose state is missing or has the wrong shape.
    pub fn load_state(&mut self, named: &BTreeMap<String, Tensor>) -> Result<(), MissingState> {
        let mut bad = Vec::new();
        tch::no_grad(|| {
            for (name, s) in self.slots.iter_mut() {
                let get = |prefix: &str| named.get(&format!("{prefix}.{name}"));
                match (get("m"), get("v"), get("step")) {
                    (Some(m), Some(v), Some(step))
                        if m.size() == s.m.size() && v.size() == s.v.size() =>
                    {
                        s.m.copy_(m);
                        s.v.copy_(v);
                        s.step = step.to_kind(Kind::Int64).int64_value(&[]);
                    }
                    _ => bad.push(name.clone()),
                }
            }
        });
        if bad.is_empty() {
            Ok(())
        } else {
            Err(MissingState(bad))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::nn::{self, Module, OptimizerConfig};
    use tch::Device;

    fn problem(vs: &VarStore) -> (nn::Linear, Tensor, Tensor) {
        let lin = crate::policy::seeded(0, || {
            nn::linear(vs.root() / "lin", 3, 2, Default::default())
        });
        let x = Tensor::of_slice(&[0.5f32, -1.0, 2.0, 1.5, 0.25, -0.75]).view([2, 3]);
        let y = Tensor::of_slice(&[1.0f32, 0.0, -1.0, 2.0]).view([2, 2]);
        (lin, x, y)
    }

    #[test]
    fn matches_libtorch_adam() {
        tch::set_num_threads(1);
        let (a, b) = (VarStore::new(Device::Cpu), VarStore::new(Device::Cpu));
        let (la, x, y) = problem(&a);
        let (lb, _, _) = problem(&b);
        let mut b_mut = b;
        b_mut.copy(&a).unwrap();
        let cfg = AdamConfig {
            lr: 0.01,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        };
        let mut ours = Adam::new(&a, cfg);
        let mut theirs = nn::Adam::default().build(&b_mut, 0.01).unwrap();
        for _ in 0..20 {
            ours.zero_grad();
            let loss = (la.forward(&x) - &y).square().mean(Kind::Float);
            loss.backward();
            ours.step();
            theirs.backward_step(&(lb.forward(&x) - &y).square().mean(Kind::Float));
        }
        for (name, t) in a.variables() {
            let u = &b_mut.variables()[&name];
            assert!(t.allclose(u, 1e-6, 1e-7, false), "{name}: {t:?} vs {u:?}");
        }
    }

    #[test]
    fn clipping_bounds_the_global_norm_and_state_round_trips() {
        tch::set_num_threads(1);
        let vs = VarStore::new(Device::Cpu);
        let (lin, x, y) = problem(&vs);
        let cfg = AdamConfig {
            lr: 0.1,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        };
        let mut opt = Adam::new(&vs, cfg);
        opt.zero_grad();
        ((lin.forward(&x) - &y).square().sum(Kind::Float) * 100.0).backward();
        let before = opt.clip_grad_norm(0.5);
        assert!(before > 0.5);
        let after: f64 = vs
            .trainable_variables()
            .iter()
            .map(|t| f64::from(t.grad().square().sum(Kind::Float)))
            .sum::<f64>()
            .sqrt();
        assert!((after - 0.5).abs() < 1e-5, "{after}");
        opt.step();
        let named: BTreeMap<String, Tensor> = opt.state().into_iter().collect();
        assert_eq!(named.len(), 6);
        let mut again = Adam::new(&vs, cfg);
        again.load_state(&named).unwrap();
        for (n, t) in again.state() {
            assert!(t.equal(&named[&n]), "{n}");
        }
        let mut partial = named;
        partial.remove("v.lin.bias");
        assert_eq!(
            again.load_state(&partial).unwrap_err(),
            MissingState(vec!["lin.bias".into()])
        );
    }
}
