//! Volumetric shape tracking (thesis 6.2.5, Allain et al. 2015): a template's samples, grouped
//! into patches, fitted frame after frame to each frame's observations by one rigid transform
//! per patch.
//!
//! # What is implemented
//!
//! - **Pose** (eq. 6.2): one [`Rigid`] `T_k` per patch, template to frame
//!   (`x_frame = T_k.apply(x_template)`). Gauss-Newton increments are taken in se(3) *about each
//!   patch's current centre*: `T_k <- E_k ∘ T_k` with `E_k(y) = exp(ω_k)(y - c_k) + c_k + v_k`,
//!   `c_k = T_k(centre of P_k)`, so that rotation and translation parameters are decoupled
//!   (conditioning).
//! - **Data term** (eqs. 6.3-6.4, [`associate`]): soft ICP re-associated at every outer
//!   iteration. Each observation is associated to its nearest *compatible* template sample under
//!   the current pose (surface to surface with normals, rotated by the patch, within
//!   [`TrackOptions::theta_max`]; inner to inner with depths within [`TrackOptions::epsilon`]),
//!   and — unless [`TrackOptions::bidirectional`] is off — each template sample to its nearest
//!   compatible observation. Each association `(y, q)` contributes
//!   `α ‖T_k(x_q) - y‖²` with the Gaussian weight `α = exp(-d² / 2σ²)` of its distance `d`,
//!   `σ = max(TrackOptions::sigma, median d)` (an IRLS of the Welsch robust penalty whose width
//!   follows the current residuals). *Departures from the thesis*: eq. 6.3 associates every
//!   observation to the best candidate of *every* patch with a weight `α_{o,k}`; here the
//!   association is the single nearest compatible sample (plus the reverse direction), and the
//!   penalty is squared (least squares) rather than the plain distance.
//! - **Prior** (eqs. 6.5-6.9, [`prior`]): the pose distance `D` over the neighbouring patch pairs
//!   of [`Template::neighbours`], summed over the points of `P_k ∪ P_l`, of the relative
//!   transforms `T_l^{-1} ∘ T_k` — exactly, through a weighted set of six points per pair with
//!   the same zeroth, first and second moments (the summands are squared norms of affine
//!   functions of `x_q`, so the moments determine the energy, its gradient and its Gauss-Newton
//!   matrix). Frames arrive one at a time (causal tracking): each frame's pose is solved
//!   *jointly with the window's mean pose* `T̄`, the other `window - 1` most recent frames held at
//!   their tracked poses: `E = E_data(T^t) + λ [Σ_{s in window} D(T^s, T̄) + μ_id D(T̄, Id)]`
//!   with `λ` = [`TrackOptions::prior_weight`], `μ_id` = [`TrackOptions::identity_weight`]
//!   (eq. 6.9 has `μ_id = 1`). *Departure*: the thesis solves all frames of the sequence
//!   jointly; here past frames are not revised.
//! - **Normalisation**: the data term is divided by the number of associations and each `D` by
//!   `Σ_pairs |P_k ∪ P_l|`, so that `λ` is the ratio of a mean squared rigidity deviation to a
//!   mean squared data residual, independent of the sample and patch counts.
//! - **Solver** ([`solve`]): Levenberg-Marquardt over the `12 K` parameters (the frame's `6 K`
//!   and the mean pose's `6 K`), normal equations assembled sparse (6×6 blocks per patch and per
//!   neighbouring pair) and factored by faer's sparse Cholesky, its symbolic analysis done once
//!   per [`Tracker`]. One LM step per association; the loop stops when no patch's point moves
//!   more than [`TrackOptions::tolerance`] in a step, or after
//!   [`TrackOptions::max_iterations`].

pub mod associate;
pub mod prior;
pub mod solve;
pub mod synthetic;

use std::collections::VecDeque;
use std::fmt;

use glam::DVec3;

use crate::Rigid;

/// What a sample is: a point inside the shape, at a known distance to the surface, or a point of
/// the surface with its normal (the two compatibility tests of thesis 6.2.5.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Kind {
    /// An inner point (a CVT site).
    Inner {
        /// Its distance to the surface (non-negative).
        depth: f64,
    },
    /// A surface point.
    Surface {
        /// The unit outward normal there.
        normal: DVec3,
    },
}

/// A point with its kind.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Sample {
    /// Its position.
    pub p: DVec3,
    /// Inner (with its depth) or surface (with its normal).
    pub kind: Kind,
}

impl Sample {
    /// The sample moved by a rigid transform: its position by `t`, its normal by `t`'s
    /// rotation (the depth of an inner point is unchanged).
    pub fn moved(&self, t: &crate::Rigid) -> Sample {
        Sample {
            p: t.apply(self.p),
            kind: match self.kind {
                Kind::Inner { depth } => Kind::Inner { depth },
                Kind::Surface { normal } => Kind::Surface {
                    normal: t.rotate(normal),
                },
            },
        }
    }
}

/// The template: its samples grouped into patches (thesis 6.2.5.2).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Template {
    /// The samples `x_q^0` (CVT sites and surface points).
    pub samples: Vec<Sample>,
    /// The patch of each sample (`< patches`).
    pub patch: Vec<u32>,
    /// The number of patches `K`.
    pub patches: usize,
    /// The neighbouring patch pairs `N` of eq. 6.5 (each pair once, in either order).
    pub neighbours: Vec<[u32; 2]>,
}

/// One frame's observations `Y^t`: its CVT sites ([`Kind::Inner`]) and its surface points
/// ([`Kind::Surface`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Observation {
    /// The observed samples.
    pub samples: Vec<Sample>,
}

/// The tracker's parameters. Lengths are in the shape's units: [`TrackOptions::for_cell_size`]
/// scales the defaults to a cell size `h`; [`Default`] is `for_cell_size(1.0)`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TrackOptions {
    /// Largest angle (radians) between an observed surface normal and a template normal (rotated
    /// by its patch) for them to be associated. Default 60°.
    pub theta_max: f64,
    /// Largest difference of depths between an observed inner point and a template inner point
    /// for them to be associated (a length). Default `h`.
    pub epsilon: f64,
    /// Frames in the temporal window of the mean pose, the current one included (thesis: 10).
    pub window: usize,
    /// Least width of the Gaussian association weight (a length). Default `h / 2`.
    pub sigma: f64,
    /// Weight `λ` of the prior (eq. 6.9) against the data term (eq. 6.4), both normalised (see
    /// the module docs). Default 0.1 (decision record 0015: on the Fox's `Run` and `Walk`,
    /// frames 0-8, the worst frame's mean surface error 0.290 h and 0.131 h against 0.732 h
    /// and 0.464 h at 1, the bar's still held; 1 had the least point error on the synthetic
    /// bent ellipsoid of `examples/track_speed.rs`).
    pub prior_weight: f64,
    /// Weight of the prior at the first outer iteration of the first frame (later frames start
    /// from the previous pose, at [`TrackOptions::prior_weight`]), halved at every
    /// step that moves little (see [`TrackOptions::anneal_step`]) down to
    /// [`TrackOptions::prior_weight`]: the template first moves nearly
    /// rigidly, then deforms (an annealing of the stiffness as in non-rigid ICP; not in the
    /// thesis). Default 10.
    pub stiffness: f64,
    /// The stiffness is halved after a step that moves no patch's point more than this (a
    /// length). Default `0.1 h`.
    pub anneal_step: f64,
    /// Weight of `D(T̄, Id)` (eq. 6.8) relative to one frame's `D(T^t, T̄)` (eq. 6.7); eq. 6.9:
    /// 1.
    pub identity_weight: f64,
    /// Associate each template sample to its nearest compatible observation too (besides each
    /// observation to its nearest template sample). Default on.
    pub bidirectional: bool,
    /// Start each frame from the constant-velocity prediction of the last two tracked poses
    /// (each patch's motion from frame `t-2` to `t-1`, `T^{t-1} ∘ (T^{t-2})^{-1}`, applied
    /// once more), not from the last pose; the first two frames start from the last pose.
    /// Default on (decision 0015: the procedural bar's fast bend, which the last pose lets
    /// the soft ICP lose).
    pub predict: bool,
    /// Most outer (association + Levenberg-Marquardt step) iterations a frame. Default 30.
    pub max_iterations: usize,
    /// Convergence: the largest move of a patch's points in one step (a length). Default
    /// `0.01 h` (tests of exact recovery set it far lower).
    pub tolerance: f64,
}

impl TrackOptions {
    /// The defaults for a shape of cell size `h` (`h = (V / N)^(1/3)`).
    pub fn for_cell_size(h: f64) -> TrackOptions {
        TrackOptions {
            theta_max: 60f64.to_radians(),
            epsilon: h,
            window: 10,
            sigma: 0.5 * h,
            prior_weight: 0.1,
            stiffness: 10.0,
            anneal_step: 0.1 * h,
            identity_weight: 1.0,
            bidirectional: true,
            predict: true,
            max_iterations: 30,
            tolerance: 0.01 * h,
        }
    }
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions::for_cell_size(1.0)
    }
}

/// Why a template, an observation or a solve was refused.
#[derive(Debug)]
pub enum TrackError {
    /// The template has no patch (`patches == 0`).
    NoPatches,
    /// `patch.len() != samples.len()`.
    PatchLength {
        /// `patch.len()`.
        labels: usize,
        /// `samples.len()`.
        samples: usize,
    },
    /// A sample's patch label is not below `patches`.
    PatchLabel {
        /// The sample.
        sample: usize,
        /// Its label.
        label: u32,
        /// The number of patches.
        patches: usize,
    },
    /// A patch holds no sample.
    EmptyPatch {
        /// The patch.
        patch: usize,
    },
    /// A neighbour pair names a patch out of range, or the same patch twice.
    BadNeighbour {
        /// Index of the pair in [`Template::neighbours`].
        pair: usize,
        /// The pair.
        patches: [u32; 2],
    },
    /// A sample has a non-finite coordinate, depth or normal, a negative depth or a zero normal.
    BadSample {
        /// `"template"` or `"observation"`.
        of: &'static str,
        /// The sample.
        sample: usize,
    },
    /// An observation without samples.
    EmptyObservation {
        /// The frame (0 for the first tracked frame).
        frame: usize,
    },
    /// No association at all could be made (every pair failed the compatibility tests).
    NoAssociation {
        /// The frame.
        frame: usize,
    },
    /// An option out of its domain.
    BadOption {
        /// The option's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sparse Cholesky factorization failed (symbolic or numeric).
    Factorization {
        /// The frame (`None`: the symbolic analysis in [`Tracker::new`]).
        frame: Option<usize>,
        /// faer's error, as text.
        detail: String,
    },
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackError::NoPatches => write!(f, "template: no patch (patches = 0)"),
            TrackError::PatchLength { labels, samples } => {
                write!(f, "template: {labels} patch labels for {samples} samples")
            }
            TrackError::PatchLabel {
                sample,
                label,
                patches,
            } => write!(
                f,
                "template: sample {sample} has patch label {label}, not below {patches} patches"
            ),
            TrackError::EmptyPatch { patch } => write!(f, "template: patch {patch} has no sample"),
            TrackError::BadNeighbour { pair, patches } => write!(
                f,
                "template: neighbour pair {pair} ({}, {}) is out of range or not two patches",
                patches[0], patches[1]
            ),
            TrackError::BadSample { of, sample } => write!(
                f,
                "{of}: sample {sample} has a non-finite or invalid position, depth or normal"
            ),
            TrackError::EmptyObservation { frame } => {
                write!(f, "frame {frame}: the observation has no sample")
            }
            TrackError::NoAssociation { frame } => write!(
                f,
                "frame {frame}: no observation is compatible with any template sample"
            ),
            TrackError::BadOption { name, value } => {
                write!(f, "track options: {name} = {value} is out of its domain")
            }
            TrackError::Factorization { frame, detail } => match frame {
                Some(k) => write!(f, "frame {k}: sparse Cholesky failed: {detail}"),
                None => write!(f, "tracker: symbolic Cholesky failed: {detail}"),
            },
        }
    }
}

impl std::error::Error for TrackError {}

/// Checks one sample: finite position, finite non-negative depth or finite non-zero normal.
fn sample_ok(s: &Sample) -> bool {
    s.p.is_finite()
        && match s.kind {
            Kind::Inner { depth } => depth.is_finite() && depth >= 0.0,
            Kind::Surface { normal } => normal.is_finite() && normal.length_squared() > 0.0,
        }
}

/// The same sample with a unit normal.
fn normalised(s: &Sample) -> Sample {
    match s.kind {
        Kind::Inner { .. } => *s,
        Kind::Surface { normal } => Sample {
            p: s.p,
            kind: Kind::Surface {
                normal: normal.normalize(),
            },
        },
    }
}

/// Checks the template's labels, patches and neighbour pairs.
fn check_template(t: &Template) -> Result<(), TrackError> {
    if t.patches == 0 {
        return Err(TrackError::NoPatches);
    }
    if t.patch.len() != t.samples.len() {
        return Err(TrackError::PatchLength {
            labels: t.patch.len(),
            samples: t.samples.len(),
        });
    }
    if let Some(i) = t.samples.iter().position(|s| !sample_ok(s)) {
        return Err(TrackError::BadSample {
            of: "template",
            sample: i,
        });
    }
    let mut count = vec![0usize; t.patches];
    for (i, &k) in t.patch.iter().enumerate() {
        if k as usize >= t.patches {
            return Err(TrackError::PatchLabel {
                sample: i,
                label: k,
                patches: t.patches,
            });
        }
        count[k as usize] += 1;
    }
    if let Some(k) = count.iter().position(|&c| c == 0) {
        return Err(TrackError::EmptyPatch { patch: k });
    }
    for (i, &[k, l]) in t.neighbours.iter().enumerate() {
        if k as usize >= t.patches || l as usize >= t.patches || k == l {
            return Err(TrackError::BadNeighbour {
                pair: i,
                patches: [k, l],
            });
        }
    }
    Ok(())
}

/// Checks the options' domains.
fn check_options(o: &TrackOptions) -> Result<(), TrackError> {
    let bad = |name, value: f64, ok: bool| {
        if ok {
            Ok(())
        } else {
            Err(TrackError::BadOption { name, value })
        }
    };
    bad(
        "theta_max",
        o.theta_max,
        o.theta_max > 0.0 && o.theta_max <= std::f64::consts::PI,
    )?;
    bad(
        "epsilon",
        o.epsilon,
        o.epsilon >= 0.0 && !o.epsilon.is_nan(),
    )?;
    bad("window", o.window as f64, o.window >= 1)?;
    bad("sigma", o.sigma, o.sigma > 0.0 && o.sigma.is_finite())?;
    bad(
        "prior_weight",
        o.prior_weight,
        o.prior_weight >= 0.0 && o.prior_weight.is_finite(),
    )?;
    bad(
        "stiffness",
        o.stiffness,
        o.stiffness >= 0.0 && o.stiffness.is_finite(),
    )?;
    bad(
        "identity_weight",
        o.identity_weight,
        o.identity_weight > 0.0 && o.identity_weight.is_finite(),
    )?;
    bad(
        "max_iterations",
        o.max_iterations as f64,
        o.max_iterations >= 1,
    )?;
    bad(
        "tolerance",
        o.tolerance,
        o.tolerance >= 0.0 && o.tolerance.is_finite(),
    )
}

/// Tracks a template through frames given in time order (thesis 6.2.5). See the module docs for
/// the model.
#[derive(Debug)]
pub struct Tracker {
    /// The template, normals made unit.
    template: Template,
    options: TrackOptions,
    /// Each patch's centre (mean of its samples) and radius (largest distance of a sample to it).
    centres: Vec<DVec3>,
    radii: Vec<f64>,
    /// The pose distance's equivalent point sets (eq. 6.6), one per neighbour pair.
    pairs: Vec<prior::PairPoints>,
    /// The sparse normal equations' pattern and symbolic Cholesky.
    system: solve::System,
    /// The current pose (last tracked frame) and mean pose.
    pose: Vec<Rigid>,
    mean: Vec<Rigid>,
    /// The pose of the frame before the last (after two frames).
    before: Option<Vec<Rigid>>,
    /// The tracked poses of the last `window - 1` frames, oldest first.
    history: VecDeque<Vec<Rigid>>,
    /// Frames tracked so far.
    frame: usize,
}

impl Tracker {
    /// Checks the template and the options, computes the patches' centres, the pose distance's
    /// point sets and the symbolic factorization of the normal equations.
    pub fn new(template: Template, options: TrackOptions) -> Result<Tracker, TrackError> {
        check_options(&options)?;
        check_template(&template)?;
        let template = Template {
            samples: template.samples.iter().map(normalised).collect(),
            ..template
        };
        let (centres, radii) = prior::centres(&template);
        let pairs = prior::pair_points(&template);
        let system = solve::System::new(template.patches, &pairs)?;
        let k = template.patches;
        Ok(Tracker {
            template,
            options,
            centres,
            radii,
            pairs,
            system,
            pose: vec![Rigid::IDENTITY; k],
            mean: vec![Rigid::IDENTITY; k],
            before: None,
            history: VecDeque::new(),
            frame: 0,
        })
    }

    /// The template (normals made unit).
    pub fn template(&self) -> &Template {
        &self.template
    }

    /// The options.
    pub fn options(&self) -> &TrackOptions {
        &self.options
    }

    /// The current mean pose `T̄` of the window (eq. 6.7), one transform per patch (defined up to
    /// a common rigid motion: only its relative transforms enter the energy).
    pub fn mean_pose(&self) -> &[Rigid] {
        &self.mean
    }

    /// Frames tracked so far.
    pub fn frames(&self) -> usize {
        self.frame
    }

    /// The pose the next frame's solve starts from: the identity for the first frame, the
    /// last pose for the second (or without [`TrackOptions::predict`]), else the constant-velocity
    /// prediction `(T^{t-1} ∘ (T^{t-2})^{-1}) ∘ T^{t-1}` per patch.
    pub fn start_pose(&self) -> Vec<Rigid> {
        match (&self.before, self.options.predict) {
            (Some(before), true) => self
                .pose
                .iter()
                .zip(before)
                .map(|(last, b)| last.compose(&b.inverse()).compose(last))
                .collect(),
            _ => self.pose.clone(),
        }
    }

    /// Tracks the next frame (frames in time order); returns the pose template -> this frame,
    /// one [`Rigid`] per patch (world coordinates: `x_frame = T_k.apply(x_template)`), starting
    /// from [`Tracker::start_pose`].
    pub fn track(&mut self, obs: &Observation) -> Result<Vec<Rigid>, TrackError> {
        if obs.samples.is_empty() {
            return Err(TrackError::EmptyObservation { frame: self.frame });
        }
        if let Some(i) = obs.samples.iter().position(|s| !sample_ok(s)) {
            return Err(TrackError::BadSample {
                of: "observation",
                sample: i,
            });
        }
        let observed: Vec<Sample> = obs.samples.iter().map(normalised).collect();
        let (pose, mean) = solve::track_frame(self, &observed)?;
        self.before = (self.frame > 0).then(|| std::mem::take(&mut self.pose));
        self.pose = pose.clone();
        self.mean = mean;
        if self.options.window > 1 {
            self.history.push_back(pose.clone());
            while self.history.len() > self.options.window - 1 {
                self.history.pop_front();
            }
        }
        self.frame += 1;
        Ok(pose)
    }
}
