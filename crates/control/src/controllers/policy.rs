//! A learned policy as a control law: a small multilayer perceptron in f32 on what the board
//! has each period, its output mapped onto the servo-arm range.
//!
//! The observation (`OBSERVATION_NAMES`, [`PolicyObserver`]) is the same for training and
//! flight: the learning environment (`ballplate_lab::policy_env`) computes it from the very
//! loop the firmware runs, so what a policy is trained on is what it flies on. Each entry is
//! scaled to order 1 by a fixed constant:
//!
//! | entries | meaning | scale |
//! |---|---|---|
//! | `x_hat`, `y_hat` | the Kalman estimate's position | [`POSITION_SCALE_M`] |
//! | `vx_hat`, `vy_hat` | the Kalman estimate's velocity | [`VELOCITY_SCALE_M_S`] |
//! | `error_x`, `error_y` | the estimate minus the set-point | [`ERROR_SCALE_M`] |
//! | `integral_x`, `integral_y` | ∫ error dt, clipped to ±[`INTEGRAL_CLIP_M_S`] | [`INTEGRAL_CLIP_M_S`] |
//! | `u_prev_x`, `u_prev_y` | u(k−1) as sent, over u_max | 1 |
//!
//! The network's two outputs a are clipped to [−1, 1] and scaled by the limits: u = a · u_max
//! per axis (the loop then projects, eq. 36). The integral stops on an axis whose output the
//! loop limited (anti-windup), and starts again with the law's memory (the ball lost, a
//! dead axis, a reset). Without an estimate the law returns `None` and the loop levels the
//! plate, as for every law.
//!
//! `no_std`, no allocation, no panic: weights live in fixed arrays of at most
//! [`LAYERS_MAX`] layers of [`WIDTH_MAX`] units, and the activations call `libm`, so the
//! host and the board compute the same bits.

use crate::config::Constraints;
use crate::law::{Action, Applied, ControlLaw, LawInputs};

/// Entries of the observation.
pub const OBSERVATION_LEN: usize = 10;

/// The observation's entries, in order (see the module's table).
pub const OBSERVATION_NAMES: [&str; OBSERVATION_LEN] = [
    "x_hat",
    "vx_hat",
    "y_hat",
    "vy_hat",
    "error_x",
    "error_y",
    "integral_x",
    "integral_y",
    "u_prev_x",
    "u_prev_y",
];

/// Scale of the estimated position, m (the panel is 322 × 247 mm: its rims lie at 1.6 and
/// 1.2 scales).
pub const POSITION_SCALE_M: f32 = 0.1;
/// Scale of the estimated velocity, m/s (a 30 mm step settles at peak speeds of about this).
pub const VELOCITY_SCALE_M_S: f32 = 0.2;
/// Scale of the error to the set-point, m.
pub const ERROR_SCALE_M: f32 = 0.05;
/// The integral of the error is clipped to ± this, and scaled by it, m·s.
pub const INTEGRAL_CLIP_M_S: f32 = 0.05;

/// Most layers of a policy network (hidden layers and the output layer).
pub const LAYERS_MAX: usize = 3;
/// Most units of a layer (and inputs of the first). Sixteen keep a full network at 3.3 kB,
/// room on a 64 kB part beside the loop's configuration.
pub const WIDTH_MAX: usize = 16;

/// Words of the longest [`Mlp::to_words`]: the layer count, then per layer its rows, columns
/// and activation, its weights and its biases.
pub const POLICY_WORDS_MAX: usize = 1 + LAYERS_MAX * (3 + WIDTH_MAX * WIDTH_MAX + WIDTH_MAX);

/// A layer's activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Activation {
    /// y = W x + b.
    Linear,
    /// y = tanh(W x + b) (`libm::tanhf`).
    Tanh,
}

/// Why a network cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyError {
    /// No layer, or more than [`LAYERS_MAX`].
    LayerCount(usize),
    /// Layer `layer` has `rows` × `cols` weights where the chain needs `cols == expected_cols`
    /// and a width of 1..=[`WIDTH_MAX`].
    Shape {
        /// The layer, from 0.
        layer: usize,
        /// Its output units.
        rows: usize,
        /// Its inputs.
        cols: usize,
        /// The inputs it must have (the observation's length, or the last layer's units).
        expected_cols: usize,
    },
    /// The last layer does not give the two actions.
    Outputs(usize),
    /// A weight or bias of layer `layer` is NaN or infinite.
    NotFinite {
        /// The layer, from 0.
        layer: usize,
    },
}

/// One dense layer, in fixed storage.
#[derive(Clone, Copy, Debug)]
struct Layer {
    rows: usize,
    cols: usize,
    /// Row-major weights, `rows × cols` used.
    weights: [[f32; WIDTH_MAX]; WIDTH_MAX],
    bias: [f32; WIDTH_MAX],
    activation: Activation,
}

const EMPTY_LAYER: Layer = Layer {
    rows: 0,
    cols: 0,
    weights: [[0.0; WIDTH_MAX]; WIDTH_MAX],
    bias: [0.0; WIDTH_MAX],
    activation: Activation::Linear,
};

/// A multilayer perceptron from the observation to the two actions.
#[derive(Clone, Copy, Debug)]
pub struct Mlp {
    layers: [Layer; LAYERS_MAX],
    count: usize,
}

impl Mlp {
    /// An empty network, to fill layer by layer with [`Mlp::push_layer`].
    pub const fn empty() -> Mlp {
        Mlp {
            layers: [EMPTY_LAYER; LAYERS_MAX],
            count: 0,
        }
    }

    /// Appends a layer of `rows` units on `cols` inputs; `weight(r, c)` and `bias(r)` give its
    /// numbers. The first layer takes the observation ([`OBSERVATION_LEN`] inputs), each next
    /// one the last one's units.
    pub fn push_layer(
        &mut self,
        rows: usize,
        cols: usize,
        weight: impl Fn(usize, usize) -> f32,
        bias: impl Fn(usize) -> f32,
        activation: Activation,
    ) -> Result<(), PolicyError> {
        let layer = self.count;
        if layer >= LAYERS_MAX {
            return Err(PolicyError::LayerCount(layer + 1));
        }
        let expected_cols = if layer == 0 {
            OBSERVATION_LEN
        } else {
            self.layers[layer - 1].rows
        };
        if cols != expected_cols || rows == 0 || rows > WIDTH_MAX {
            return Err(PolicyError::Shape {
                layer,
                rows,
                cols,
                expected_cols,
            });
        }
        let l = &mut self.layers[layer];
        l.rows = rows;
        l.cols = cols;
        l.activation = activation;
        for r in 0..rows {
            for c in 0..cols {
                l.weights[r][c] = weight(r, c);
            }
            l.bias[r] = bias(r);
        }
        let finite = l.weights[..rows]
            .iter()
            .all(|row| row[..cols].iter().all(|v| v.is_finite()))
            && l.bias[..rows].iter().all(|v| v.is_finite());
        if !finite {
            *l = EMPTY_LAYER;
            return Err(PolicyError::NotFinite { layer });
        }
        self.count += 1;
        Ok(())
    }

    /// Checks the finished network: at least one layer, two outputs.
    pub fn finish(self) -> Result<Mlp, PolicyError> {
        if self.count == 0 {
            return Err(PolicyError::LayerCount(0));
        }
        let outputs = self.layers[self.count - 1].rows;
        if outputs != 2 {
            return Err(PolicyError::Outputs(outputs));
        }
        Ok(self)
    }

    /// The linear network of a state feedback u = −K (x − x_sp) with limits `u_max` (rad):
    /// a preset's LQR as a policy, to start training from or to compare with.
    pub fn state_feedback(k: &[[f32; 4]; 2], u_max: [f32; 2]) -> Result<Mlp, PolicyError> {
        let mut w = [[0.0f32; OBSERVATION_LEN]; 2];
        for n in 0..2 {
            if u_max[n] > 0.0 {
                // error_n is (x̂ − x_sp) / ERROR_SCALE_M, the velocity x̂' / VELOCITY_SCALE_M_S;
                // a = u / u_max.
                w[n][4] = -k[n][0] * ERROR_SCALE_M / u_max[n];
                w[n][1] = -k[n][1] * VELOCITY_SCALE_M_S / u_max[n];
                w[n][5] = -k[n][2] * ERROR_SCALE_M / u_max[n];
                w[n][3] = -k[n][3] * VELOCITY_SCALE_M_S / u_max[n];
            }
        }
        let mut net = Mlp::empty();
        net.push_layer(
            2,
            OBSERVATION_LEN,
            |r, c| w[r][c],
            |_| 0.0,
            Activation::Linear,
        )?;
        net.finish()
    }

    /// The network as the PIL link carries it (its `G` message): the layer count, then per
    /// layer rows, columns, activation (0 linear, 1 tanh), the weights row by row and the
    /// biases, floats as their bits, so the image runs the very weights the host does.
    /// Returns the number of words written into `out` (at least [`POLICY_WORDS_MAX`] long),
    /// or `None` when `out` is too short.
    pub fn to_words(&self, out: &mut [u32]) -> Option<usize> {
        let mut i = 0;
        let mut put = |w: u32| -> Option<()> {
            *out.get_mut(i)? = w;
            i += 1;
            Some(())
        };
        put(self.count as u32)?;
        for l in &self.layers[..self.count.min(LAYERS_MAX)] {
            put(l.rows as u32)?;
            put(l.cols as u32)?;
            put(u32::from(l.activation == Activation::Tanh))?;
            for row in &l.weights[..l.rows] {
                for &w in &row[..l.cols] {
                    put(w.to_bits())?;
                }
            }
            for &b in &l.bias[..l.rows] {
                put(b.to_bits())?;
            }
        }
        Some(i)
    }

    /// Reads [`Mlp::to_words`]; `None` unless the words are exactly a network that fits
    /// (shapes, finite numbers, two outputs).
    pub fn from_words(words: &[u32]) -> Option<Mlp> {
        let (&count, mut rest) = words.split_first()?;
        let mut net = Mlp::empty();
        for _ in 0..count {
            let [rows, cols, act] = *rest.first_chunk::<3>()?;
            let (rows, cols) = (rows as usize, cols as usize);
            if rows > WIDTH_MAX || cols > WIDTH_MAX {
                return None;
            }
            let activation = match act {
                0 => Activation::Linear,
                1 => Activation::Tanh,
                _ => return None,
            };
            let body = rest.get(3..3 + rows * cols + rows)?;
            let (w, b) = body.split_at(rows * cols);
            net.push_layer(
                rows,
                cols,
                |r, c| f32::from_bits(w[r * cols + c]),
                |r| f32::from_bits(b[r]),
                activation,
            )
            .ok()?;
            rest = &rest[3 + rows * cols + rows..];
        }
        if !rest.is_empty() {
            return None;
        }
        net.finish().ok()
    }

    /// Number of layers.
    pub fn layer_count(&self) -> usize {
        self.count
    }

    /// The network's two outputs on observation `obs`.
    pub fn forward(&self, obs: &[f32; OBSERVATION_LEN]) -> [f32; 2] {
        let mut a = [0.0f32; WIDTH_MAX];
        let mut b = [0.0f32; WIDTH_MAX];
        a[..OBSERVATION_LEN].copy_from_slice(obs);
        for l in &self.layers[..self.count.min(LAYERS_MAX)] {
            let rows = l.rows.min(WIDTH_MAX);
            let cols = l.cols.min(WIDTH_MAX);
            for ((out, w), bias) in b[..rows].iter_mut().zip(&l.weights).zip(&l.bias) {
                let mut sum = *bias;
                for (wi, ai) in w[..cols].iter().zip(&a[..cols]) {
                    sum += wi * ai;
                }
                *out = match l.activation {
                    Activation::Linear => sum,
                    Activation::Tanh => libm::tanhf(sum),
                };
            }
            core::mem::swap(&mut a, &mut b);
        }
        [a[0], a[1]]
    }
}

/// The policy's observation and the memory it needs (the error's integral): shared by the
/// law and the learning environment, which must compute the same numbers. As a law of its
/// own it only observes (`control` levels the plate): the learning environment runs the
/// loop around it and hands the action in between [`crate::ControlLoop::observe`] and
/// [`crate::ControlLoop::act`].
#[derive(Clone, Copy, Debug, Default)]
pub struct PolicyObserver {
    /// ∫ (x̂ − x_sp) dt per axis, m·s, within ±[`INTEGRAL_CLIP_M_S`].
    integral: [f32; 2],
    /// The integral before this period's step, restored on an axis the loop limited.
    before: [f32; 2],
    /// The action was clipped to [−1, 1] on an axis this period ([`action_to_target`]).
    clipped: [bool; 2],
}

impl PolicyObserver {
    /// The observation of this period, with the integral advanced by one period; `None`
    /// without an estimate (the loop levels the plate; the integral is untouched).
    pub fn observe(&mut self, i: &LawInputs<'_>) -> Option<[f32; OBSERVATION_LEN]> {
        let x = i.estimate?;
        let error = [x[0] - i.setpoint[0], x[2] - i.setpoint[1]];
        self.before = self.integral;
        self.clipped = [false; 2];
        for (n, e) in error.iter().enumerate() {
            let next = self.integral[n] + e * i.model.ts;
            // A non-finite error (a diverged estimate) must not poison the memory.
            if next.is_finite() {
                self.integral[n] = next.clamp(-INTEGRAL_CLIP_M_S, INTEGRAL_CLIP_M_S);
            }
        }
        let u_max = i.constraints.u_max;
        let scaled_u = |n: usize| {
            if u_max[n] > 0.0 {
                i.u_prev[n] / u_max[n]
            } else {
                0.0
            }
        };
        Some([
            x[0] / POSITION_SCALE_M,
            x[1] / VELOCITY_SCALE_M_S,
            x[2] / POSITION_SCALE_M,
            x[3] / VELOCITY_SCALE_M_S,
            error[0] / ERROR_SCALE_M,
            error[1] / ERROR_SCALE_M,
            self.integral[0] / INTEGRAL_CLIP_M_S,
            self.integral[1] / INTEGRAL_CLIP_M_S,
            scaled_u(0),
            scaled_u(1),
        ])
    }

    /// Marks the axes whose action this period was clipped to [−1, 1] before the loop saw
    /// it: they count as limited (the loop cannot tell).
    pub fn set_clipped(&mut self, clipped: [bool; 2]) {
        self.clipped = clipped;
    }

    /// ∫ (x̂ − x_sp) dt per axis now, m·s.
    pub fn integral(&self) -> [f32; 2] {
        self.integral
    }
}

impl ControlLaw for PolicyObserver {
    /// Observing alone decides nothing: the plate is levelled.
    fn control(&mut self, _i: &LawInputs<'_>) -> Option<Action> {
        None
    }

    /// An axis the loop limited takes back this period's integration (anti-windup).
    fn applied(&mut self, applied: &Applied) {
        for n in 0..2 {
            if applied.limited(n) || self.clipped[n] {
                self.integral[n] = self.before[n];
            }
        }
    }

    fn reset(&mut self) {
        *self = PolicyObserver::default();
    }

    fn reset_axis(&mut self, axis: usize) {
        let a = axis.min(1);
        self.integral[a] = 0.0;
        self.before[a] = 0.0;
    }
}

/// Actions a as servo-arm targets: a clipped to [−1, 1], u = a · u_max per axis (a NaN stays
/// NaN, and the loop holds u(k−1) on that axis); and per axis whether a was clipped.
pub fn action_to_target(a: [f32; 2], constraints: &Constraints) -> ([f32; 2], [bool; 2]) {
    (
        [0, 1].map(|n| a[n].clamp(-1.0, 1.0) * constraints.u_max[n]),
        [0, 1].map(|n| a[n].abs() > 1.0),
    )
}

/// The policy law: [`PolicyObserver`] → [`Mlp`] → [`action_to_target`].
#[derive(Clone, Copy, Debug)]
pub struct PolicyLaw {
    net: Mlp,
    observer: PolicyObserver,
}

impl PolicyLaw {
    /// The law of network `net`, with no memory yet.
    pub fn new(net: Mlp) -> PolicyLaw {
        PolicyLaw {
            net,
            observer: PolicyObserver::default(),
        }
    }

    /// The network.
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// The observation's memory.
    pub fn observer(&self) -> &PolicyObserver {
        &self.observer
    }
}

impl ControlLaw for PolicyLaw {
    fn control(&mut self, i: &LawInputs<'_>) -> Option<Action> {
        let obs = self.observer.observe(i)?;
        let (target, clipped) = action_to_target(self.net.forward(&obs), i.constraints);
        self.observer.set_clipped(clipped);
        Some(Action::Target(target))
    }

    fn applied(&mut self, applied: &Applied) {
        self.observer.applied(applied);
    }

    fn reset(&mut self) {
        self.observer.reset();
    }

    fn reset_axis(&mut self, axis: usize) {
        self.observer.reset_axis(axis);
    }
}
