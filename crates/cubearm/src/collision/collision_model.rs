//! The collision model of a robot: its boxes, the pairs to test, and the checks.

use super::ball::Ball;
use super::reach::{axis_distance_bound, pair_clearance, JointRange};
use super::{
    intersect_obb_obb, Body, BoxId, BoxPair, CollisionData, CollisionError, CollisionOptions,
    Contact, Obb, SkipReason, SkippedPair,
};
use crate::kinematics::link_poses_into;
use crate::model::{check_len, JointKind, Model};
use nalgebra::Vector3;

/// Cuts per box axis when covering a box with balls for the reach bounds (see [`Ball::cover`]).
const COVER_CUTS: usize = 8;

/// `sqrt(3)`: growing every half extent of a box by `g` grows its bounding sphere by at most
/// `sqrt(3) g`.
const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Unreachable pairs are tested once their clearance is within `sqrt(3) margin` plus this, m:
/// covers rounding in the bound and [`super::SAT_EPSILON`]'s (tiny) widening of edge-edge tests.
const FALLBACK_SLACK: f64 = 1e-5;

/// One robot box as the model keeps it.
#[derive(Debug, Clone)]
struct ModelBox {
    id: BoxId,
    /// Chain number of the body: 0 base, k link k.
    body: usize,
    /// The box in its body frame.
    local: Obb,
    /// Whether `local.rotation` is the identity (the world rotation is then the body's).
    aligned: bool,
}

/// The tested pairs of two bodies: `rows[row_start..row_end]`, each row one box of `body_a`
/// with its partners, contiguous in the pair list.
#[derive(Debug, Clone)]
struct Block {
    body_a: usize,
    body_b: usize,
    row_start: usize,
    row_end: usize,
}

/// Box `ia` (flat) of a block's first body and its partners `pair_index[start..end]`.
#[derive(Debug, Clone)]
struct Row {
    ia: usize,
    start: usize,
    end: usize,
}

/// The collision model of a robot (the paper's section III): every box of the base and the
/// links, the list of box pairs that are tested, the pairs that are skipped with the reason,
/// and bounds used to sample trajectories. Constant once built; the checks write into a
/// [`CollisionData`].
///
/// # Which pairs are skipped, and why that is safe
/// * [`SkipReason::SameBody`]: the relative pose of two boxes on one body never changes.
/// * [`SkipReason::Adjacent`] (option): base and link 1, link `i` and `i + 1` meet at their
///   joint; the joint limits keep the real parts apart (a modelling assumption of the paper,
///   not a proof).
/// * [`SkipReason::Listed`]: the robot file lists the two bodies
///   ([`Model::skip_pairs`]); a person's word (MoveIt's SRDF rule), not a proof. Checked after
///   the adjacency rule, so a listed adjacent pair is reported as listed only with
///   `skip_adjacent = false`.
/// * [`SkipReason::Unreachable`] (option), a proof: for boxes `a` on body `A` and `b` on body
///   `B > A`, each box is covered by balls (cells of the box, see `Ball::cover`). A ball fixed in
///   link frame `i` is carried to frame `i - 1` as joint `i` moves over its whole (widened)
///   range by enclosing the arc its centre sweeps (chord-midpoint ball for spans below pi, the
///   circle's ball otherwise; for a prismatic joint the segment it slides along) and adding the
///   radii: the result holds every position the ball can take. Sweeping `a`'s ball forward through joints `A + 1 .. j - 1` and `b`'s backward
///   through `B .. j + 1`, the distance between the two swept balls' centres is minimised
///   exactly over joint `j`'s range; that minimum less both radii is a lower bound of the
///   distance between the two cells over all configurations. The best bound over `j` is kept,
///   the smallest over cell pairs is the pair's `clearance`; a pair is skipped only if
///   `clearance > options.min_clearance`. Every operation only enlarges sets (plus 1e-9 m of
///   slack per step for rounding), so the bound never exceeds the true distance.
///   The proof covers the joint limits widened by `options.limit_padding`; a check at a
///   configuration more than half the padding outside the limits, or with a margin of at least
///   `clearance / sqrt(3)` (where the grown boxes of [`intersect_obb_obb`] could meet), tests
///   that pair as well, so every check answers exactly as testing all non-adjacent, non-listed
///   pairs would.
///
/// # Example
/// ```
/// use cubearm::collision::{Body, CollisionModel, CollisionOptions};
/// use cubearm::model::Obb;
/// use nalgebra::{Matrix3, Vector3};
/// let mut robot = cubearm::Model::builtin("powercube6").unwrap();
/// // the joint-1 module on the base, the forearm pipe in link frame 4 (z4 from -0.33 to -0.09 m)
/// let cube = Obb { center: Vector3::new(0.0, 0.0, 0.045), rotation: Matrix3::identity(), size: Vector3::repeat(0.09) };
/// let pipe = Obb { center: Vector3::new(0.0, 0.0, -0.21), rotation: Matrix3::identity(), size: Vector3::new(0.06, 0.06, 0.24) };
/// robot.base_boxes.push(cube);
/// robot.joints[3].boxes.push(pipe);
/// let model = CollisionModel::new(&robot, CollisionOptions::default()).unwrap();
/// let mut data = model.data();
/// assert!(!model.check(&mut data, &[0.0; 6], &[], 0.01));
/// // shoulder 40 deg down, forearm folded back under the upper arm: through the module
/// let folded = [0.0, 40f64.to_radians(), -225f64.to_radians(), 0.0, 0.0, 0.0];
/// assert!(model.check(&mut data, &folded, &[], 0.0));
/// let hit = model.collisions(&mut data, &folded, &[], 0.0);
/// assert_eq!((hit[0].a.body, hit[0].b.body), (Body::Base, Body::Link(4)));
/// ```
#[derive(Debug, Clone)]
pub struct CollisionModel {
    model: Model,
    /// Whether the model's base frame is the identity (base boxes are then in the world).
    base_identity: bool,
    options: CollisionOptions,
    boxes: Vec<ModelBox>,
    /// Per body (0 base, k link k): range of its boxes in `boxes`.
    body_range: Vec<(usize, usize)>,
    /// Per body: a sphere holding its boxes, centre in the body frame and radius, m.
    body_sphere: Vec<(Vector3<f64>, f64)>,
    /// Per box: bounding radius, m.
    box_radius: Vec<f64>,
    pairs: Vec<BoxPair>,
    /// Flat box indices of `pairs`.
    pair_index: Vec<(usize, usize)>,
    blocks: Vec<Block>,
    rows: Vec<Row>,
    skipped: Vec<SkippedPair>,
    /// Unreachable pairs as (clearance, flat a, flat b), by increasing clearance.
    fallback: Vec<(f64, usize, usize)>,
    /// `reach[(j - 1) * dof + k - 1]`: upper bound of the distance from joint j's axis to link
    /// k's boxes at any joint angles, m (0 for j > k).
    reach: Vec<f64>,
    /// Per joint: whether it slides (its speed moves points at that speed, whatever their reach).
    prismatic: Vec<bool>,
    /// Joint ranges widened by half the padding: outside them the unreachable pairs are tested.
    safe_lo: Vec<f64>,
    safe_hi: Vec<f64>,
}

impl CollisionModel {
    /// Builds the model: collects the boxes, computes the pair list once and the reach bounds.
    ///
    /// # Arguments
    /// * `model` - the arm; its `base_boxes` and `joints[i].boxes` are the boxes (copied).
    /// * `options` - which pairs to skip, see [`CollisionOptions`].
    ///
    /// # Returns
    /// The model, with every robot box pair either in [`CollisionModel::pairs`] or in
    /// [`CollisionModel::skipped`] with its reason.
    ///
    /// # Errors
    /// [`CollisionError::InvalidOption`] for out-of-range numeric options.
    ///
    /// # Example
    /// ```
    /// use cubearm::collision::{CollisionModel, CollisionOptions};
    /// let m = CollisionModel::new(&cubearm::Robot::powercube6(), CollisionOptions::default()).unwrap();
    /// assert_eq!(m.pairs().len() + m.skipped().len(), m.num_boxes() * (m.num_boxes().max(1) - 1) / 2);
    /// ```
    pub fn new(model: &Model, options: CollisionOptions) -> Result<Self, CollisionError> {
        options.validate()?;
        let robot = model;
        let dof = model.dof();
        let mut boxes = Vec::new();
        let mut body_range = vec![(0, 0); dof + 1];
        for (body, range) in body_range.iter_mut().enumerate() {
            let list = if body == 0 {
                &robot.base_boxes
            } else {
                &robot.joints[body - 1].boxes
            };
            let start = boxes.len();
            for (index, b) in list.iter().enumerate() {
                boxes.push(ModelBox {
                    id: BoxId {
                        body: Body::from_chain_index(body),
                        index,
                    },
                    body,
                    local: Obb::from_model(b),
                    aligned: b.rotation == nalgebra::Matrix3::identity(),
                });
            }
            *range = (start, boxes.len());
        }
        let box_radius: Vec<f64> = boxes.iter().map(|b| b.local.bounding_radius()).collect();
        let body_sphere: Vec<_> = body_range
            .iter()
            .map(|&(s, e)| body_sphere(&boxes[s..e]))
            .collect();
        let pad = options.limit_padding;
        let joints: Vec<JointRange> = robot
            .joints
            .iter()
            .map(|j| JointRange::new(j.mdh, j.kind, j.limits.q_min - pad, j.limits.q_max + pad))
            .collect();
        let cover: Vec<Vec<Ball>> = boxes
            .iter()
            .map(|b| Ball::cover(&b.local, COVER_CUTS))
            .collect();

        let listed = |a: usize, b: usize| model.skip_pairs.iter().find(|p| p.ordered() == [a, b]);
        let mut pairs = Vec::new();
        let mut pair_index = Vec::new();
        let mut blocks = Vec::new();
        let mut rows = Vec::new();
        let mut skipped = Vec::new();
        let mut fallback = Vec::new();
        for body_a in 0..=dof {
            for body_b in body_a..=dof {
                let row_start = rows.len();
                let (sa, ea) = body_range[body_a];
                let (sb, eb) = body_range[body_b];
                for ia in sa..ea {
                    let start = pairs.len();
                    for ib in sb.max(ia + 1)..eb {
                        let pair = BoxPair {
                            a: boxes[ia].id,
                            b: boxes[ib].id,
                        };
                        let reason = if body_a == body_b {
                            Some(SkipReason::SameBody)
                        } else if options.skip_adjacent && body_b == body_a + 1 {
                            Some(SkipReason::Adjacent)
                        } else if let Some(p) = listed(body_a, body_b) {
                            Some(SkipReason::Listed {
                                reason: p.reason.clone(),
                            })
                        } else if options.skip_unreachable {
                            let c = pair_clearance(&joints, body_a, &cover[ia], body_b, &cover[ib]);
                            (c > options.min_clearance)
                                .then_some(SkipReason::Unreachable { clearance: c })
                        } else {
                            None
                        };
                        match reason {
                            Some(reason) => {
                                if let SkipReason::Unreachable { clearance } = reason {
                                    fallback.push((clearance, ia, ib));
                                }
                                skipped.push(SkippedPair { pair, reason });
                            }
                            None => {
                                pairs.push(pair);
                                pair_index.push((ia, ib));
                            }
                        }
                    }
                    if pairs.len() > start {
                        rows.push(Row {
                            ia,
                            start,
                            end: pairs.len(),
                        });
                    }
                }
                if rows.len() > row_start {
                    blocks.push(Block {
                        body_a,
                        body_b,
                        row_start,
                        row_end: rows.len(),
                    });
                }
            }
        }
        fallback.sort_by(|x, y| x.0.total_cmp(&y.0));

        let mut reach = vec![0.0; dof * dof];
        // over every angle, so that the speed bound holds off the limits too (for the paper's
        // arm every range spans at least pi anyway, which sweeps the same balls); a slide over
        // its padded range
        let any_angle: Vec<JointRange> = robot
            .joints
            .iter()
            .zip(&joints)
            .map(|(j, padded)| match j.kind {
                JointKind::Revolute => JointRange {
                    lo: -std::f64::consts::PI,
                    hi: std::f64::consts::PI,
                    ..*padded
                },
                JointKind::Prismatic => *padded,
            })
            .collect();
        for k in 1..=dof {
            let (s, e) = body_range[k];
            if s == e {
                continue;
            }
            // the distance from an axis is convex, so over a box it is largest at a corner:
            // sweeping the corners (balls of radius 0) bounds every point of the boxes
            let corners: Vec<Ball> = boxes[s..e]
                .iter()
                .flat_map(|b| b.local.vertices())
                .map(|c| Ball { c, r: 0.0 })
                .collect();
            let cells: Vec<Ball> = cover[s..e].iter().flatten().copied().collect();
            // bound via link lengths: |x in frame j| <= |x in frame k| + sum of the offsets
            let corner = boxes[s..e]
                .iter()
                .flat_map(|b| b.local.vertices())
                .map(|v| v.norm())
                .fold(0.0, f64::max);
            for j in 1..=k {
                let offsets: f64 = (j + 1..=k)
                    .map(|m| {
                        let r = &any_angle[m - 1];
                        let d = match r.kind {
                            JointKind::Revolute => r.row.d.abs(),
                            JointKind::Prismatic => r.lo.abs().max(r.hi.abs()),
                        };
                        r.row.a.hypot(d)
                    })
                    .sum();
                let by_length = corner + offsets + 1e-9;
                let by_corners = axis_distance_bound(&any_angle, j, k, &corners);
                let by_cells = axis_distance_bound(&any_angle, j, k, &cells);
                reach[(j - 1) * dof + k - 1] = by_length.min(by_corners).min(by_cells);
            }
        }
        let half = 0.5 * pad;
        Ok(CollisionModel {
            model: model.clone(),
            base_identity: model.base.is_identity(),
            options,
            boxes,
            body_range,
            body_sphere,
            box_radius,
            pairs,
            pair_index,
            blocks,
            rows,
            skipped,
            fallback,
            reach,
            prismatic: robot
                .joints
                .iter()
                .map(|j| j.kind == JointKind::Prismatic)
                .collect(),
            safe_lo: robot.joints.iter().map(|j| j.limits.q_min - half).collect(),
            safe_hi: robot.joints.iter().map(|j| j.limits.q_max + half).collect(),
        })
    }

    /// The arm the model was built from.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Number of bodies: the base and one per link (dof + 1).
    pub fn num_bodies(&self) -> usize {
        self.body_range.len()
    }

    /// The options the model was built with.
    pub fn options(&self) -> &CollisionOptions {
        &self.options
    }

    /// Number of robot boxes (base and links).
    pub fn num_boxes(&self) -> usize {
        self.boxes.len()
    }

    /// Every robot box, base first then links 1 to dof, each in file order.
    pub fn box_ids(&self) -> impl Iterator<Item = BoxId> + '_ {
        self.boxes.iter().map(|b| b.id)
    }

    /// The pairs every check tests, ordered by body pair then box.
    pub fn pairs(&self) -> &[BoxPair] {
        &self.pairs
    }

    /// The pairs not tested, each with its reason, in the same order.
    pub fn skipped(&self) -> &[SkippedPair] {
        &self.skipped
    }

    /// A fresh scratch for this model's checks.
    pub fn data(&self) -> CollisionData {
        CollisionData::new(self)
    }

    /// An upper bound of the distance from joint `j`'s axis to any point of link `k`'s boxes,
    /// over all configurations (any joint angles), m.
    ///
    /// # Arguments
    /// * `j` - joint, 1 to dof.
    /// * `k` - link, 1 to dof.
    ///
    /// # Returns
    /// The smallest of three bounds: the boxes' corners swept back to frame `j` over every angle
    /// (the distance from an axis is convex, so its largest value over a box is at a corner),
    /// the boxes' cover balls swept the same way (distance of the swept balls from frame `j`'s
    /// z axis, the joint axis), and the farthest box corner from link frame `k`'s origin plus the
    /// MDH offsets `hypot(a, d)` of joints `j + 1 .. k`. 0 if `j > k` (joint `j` does not move
    /// link `k`) or link `k` has no boxes.
    ///
    /// # Panics
    /// If `j` or `k` is not in 1 to dof.
    pub fn reach_radius(&self, j: usize, k: usize) -> f64 {
        let dof = self.model.dof();
        assert!(
            (1..=dof).contains(&j) && (1..=dof).contains(&k),
            "joint and link are 1 to {dof}, got {j} and {k}"
        );
        self.reach[(j - 1) * dof + k - 1]
    }

    /// An upper bound of the speed of any point of any box when every joint `j` moves at most at
    /// `max_velocity[j]` (rad/s, m/s for a prismatic joint): `max_k sum_{j <= k} V_j r_{j,k}`,
    /// m/s, with `r_{j,k}` = [`CollisionModel::reach_radius`] (a point at distance `r` from an
    /// axis turning at `w` moves at `w r`; the velocities of the joints up the chain add), and
    /// `r_{j,k} = 1` for a prismatic joint `j` (a slide moves every point at its speed).
    ///
    /// # Panics
    /// If `max_velocity` does not have the model's dof.
    pub fn max_point_speed(&self, max_velocity: &[f64]) -> f64 {
        let dof = self.model.dof();
        check_len("max_point_speed: max_velocity", dof, max_velocity.len());
        (1..=dof)
            .map(|k| {
                (1..=k)
                    .map(|j| {
                        let r = if self.prismatic[j - 1] {
                            1.0
                        } else {
                            self.reach[(j - 1) * dof + k - 1]
                        };
                        max_velocity[j - 1].abs() * r
                    })
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }

    /// The time step for sampling a trajectory: short enough that no box point moves more than
    /// `margin / 2` between samples, and no joint more than `limit_padding / 2` (the latter keeps
    /// the unreachable-pair proof valid between samples, see
    /// [`super::first_collision_along_trajectory`]).
    ///
    /// # Arguments
    /// * `max_velocity` - bounds `|qd_j| <= V_j`, rad/s (m/s), each finite and > 0, the dof.
    /// * `margin` - m, finite and > 0.
    ///
    /// # Returns
    /// `min(margin / (2 s), limit_padding / (2 max_j V_j))` s, with `s` =
    /// [`CollisionModel::max_point_speed`]; a zero padding drops the second term.
    ///
    /// # Errors
    /// [`CollisionError::InvalidMargin`], [`CollisionError::InvalidVelocityBound`].
    ///
    /// # Panics
    /// If `max_velocity` does not have the model's dof.
    pub fn trajectory_step(
        &self,
        max_velocity: &[f64],
        margin: f64,
    ) -> Result<f64, CollisionError> {
        if !(margin.is_finite() && margin > 0.0) {
            return Err(CollisionError::InvalidMargin(margin));
        }
        for (j, &v) in max_velocity.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(CollisionError::InvalidVelocityBound {
                    joint: j + 1,
                    value: v,
                });
            }
        }
        let speed = self.max_point_speed(max_velocity);
        let by_margin = if speed > 0.0 {
            0.5 * margin / speed
        } else {
            f64::INFINITY
        };
        let vmax = max_velocity.iter().copied().fold(0.0, f64::max);
        let pad = self.options.limit_padding;
        let by_pad = if pad > 0.0 {
            0.5 * pad / vmax
        } else {
            f64::INFINITY
        };
        Ok(by_margin.min(by_pad))
    }

    /// Whether any tested pair, or any robot box and environment box, is closer than `margin` at
    /// configuration `q`. Allocates nothing.
    ///
    /// # Arguments
    /// * `data` - scratch (from [`CollisionModel::data`]; resized if it came from another model).
    /// * `q` - joint values (rad or m), the model's dof. Outside the joint limits (by more than
    ///   half the padding) the unreachable pairs are tested too, so the answer stays correct.
    ///   NaN values give `true`.
    /// * `env` - environment boxes in the world frame (half extents >= 0, see
    ///   [`Obb::validate`]).
    /// * `margin` - m; pairs closer than this collide (see [`intersect_obb_obb`] for how; negative
    ///   is 0, NaN makes everything collide).
    ///
    /// # Returns
    /// `true` if some pair collides (stops at the first), `false` if the configuration is free.
    ///
    /// # Panics
    /// If `q` does not have the model's dof.
    ///
    /// # Example
    /// See [`CollisionModel`].
    pub fn check(&self, data: &mut CollisionData, q: &[f64], env: &[Obb], margin: f64) -> bool {
        self.run(data, q, env, margin, false, &mut |_| true)
    }

    /// Every colliding pair at `q` (see [`CollisionModel::check`] for the arguments): robot pairs
    /// first (in [`CollisionModel::pairs`] order, then unreachable pairs if tested), then robot
    /// box against environment box.
    pub fn collisions(
        &self,
        data: &mut CollisionData,
        q: &[f64],
        env: &[Obb],
        margin: f64,
    ) -> Vec<Contact> {
        let mut out = Vec::new();
        self.collisions_into(data, q, env, margin, &mut out);
        out
    }

    /// As [`CollisionModel::collisions`], into `out` (cleared first), allocating only if `out`
    /// must grow.
    pub fn collisions_into(
        &self,
        data: &mut CollisionData,
        q: &[f64],
        env: &[Obb],
        margin: f64,
        out: &mut Vec<Contact>,
    ) {
        out.clear();
        self.run(data, q, env, margin, false, &mut |c| {
            out.push(c);
            false
        });
    }

    /// Every robot box in the world frame at `q` (rad or m), in [`CollisionModel::box_ids`]
    /// order, for drawing and for comparison with other libraries.
    ///
    /// # Panics
    /// If `q` does not have the model's dof.
    pub fn boxes_world(&self, q: &[f64]) -> Vec<(BoxId, Obb)> {
        let mut data = self.data();
        self.update(&mut data, q);
        self.boxes
            .iter()
            .map(|b| (b.id, b.local.transformed(&data.frames[b.body])))
            .collect()
    }

    /// Starts a check at `q`: body poses and spheres into `data`, every box marked stale.
    fn update(&self, data: &mut CollisionData, q: &[f64]) {
        check_len("collision check: q", self.model.dof(), q.len());
        data.fit(self.boxes.len(), self.num_bodies());
        data.generation = data.generation.wrapping_add(1);
        data.frames[0] = self.model.base;
        link_poses_into(&self.model, q, &mut data.frames[1..]);
        for body in 0..self.num_bodies() {
            let (c, r) = self.body_sphere[body];
            let f = &data.frames[body];
            data.body_center[body] = f.r * c + f.p;
            data.body_radius[body] = r;
        }
    }

    /// Box `k` in the world frame, computed at most once per check.
    #[inline]
    fn ensure(&self, data: &mut CollisionData, k: usize) {
        if data.stamp[k] == data.generation {
            return;
        }
        let b = &self.boxes[k];
        data.world[k] = if b.body == 0 && self.base_identity {
            b.local
        } else {
            let f = &data.frames[b.body];
            if b.aligned {
                Obb {
                    center: f.r * b.local.center + f.p,
                    rotation: f.r,
                    half_extents: b.local.half_extents,
                }
            } else {
                b.local.transformed(f)
            }
        };
        data.stamp[k] = data.generation;
    }

    /// Whether boxes `ia` and `ib` (flat indices) are closer than the margin; `grow` is the
    /// sphere growth of one box, `sqrt(3) margin / 2`.
    #[inline]
    fn test_pair(
        &self,
        data: &mut CollisionData,
        ia: usize,
        ib: usize,
        margin: f64,
        grow: f64,
    ) -> bool {
        self.ensure(data, ia);
        self.ensure(data, ib);
        let (a, b) = (&data.world[ia], &data.world[ib]);
        let s = self.box_radius[ia] + self.box_radius[ib] + 2.0 * grow;
        if (a.center - b.center).norm_squared() > s * s {
            return false;
        }
        intersect_obb_obb(a, b, margin)
    }

    /// The one loop behind the checks: `found` is called for each colliding pair and returns
    /// whether to stop. Returns whether anything was found.
    pub(crate) fn run(
        &self,
        data: &mut CollisionData,
        q: &[f64],
        env: &[Obb],
        margin: f64,
        force_all: bool,
        found: &mut dyn FnMut(Contact) -> bool,
    ) -> bool {
        self.update(data, q);
        // spheres grow by at most sqrt(3) * margin / 2 each (NaN: no culling)
        let grow = SQRT3
            * 0.5
            * if margin.is_nan() {
                f64::NAN
            } else {
                margin.max(0.0)
            };
        let apart = |data: &CollisionData, ba: usize, cb: &Vector3<f64>, rb: f64| {
            let s = data.body_radius[ba] + rb + 2.0 * grow;
            (data.body_center[ba] - cb).norm_squared() > s * s
        };
        let mut any = false;
        for block in &self.blocks {
            let (ba, bb) = (block.body_a, block.body_b);
            let (cb, rb) = (data.body_center[bb], data.body_radius[bb]);
            if apart(data, ba, &cb, rb) {
                continue;
            }
            for row in &self.rows[block.row_start..block.row_end] {
                let ia = row.ia;
                self.ensure(data, ia);
                // box a against the whole of body b
                let s = self.box_radius[ia] + rb + 2.0 * grow;
                if (data.world[ia].center - cb).norm_squared() > s * s {
                    continue;
                }
                for &(_, ib) in &self.pair_index[row.start..row.end] {
                    if self.test_pair(data, ia, ib, margin, grow) {
                        any = true;
                        if found(Contact {
                            a: self.boxes[ia].id,
                            b: self.boxes[ib].id,
                        }) {
                            return true;
                        }
                    }
                }
            }
        }
        let outside = force_all
            || margin.is_nan()
            || q.iter()
                .zip(self.safe_lo.iter().zip(&self.safe_hi))
                .any(|(v, (lo, hi))| !(*v >= *lo && *v <= *hi));
        for &(clearance, ia, ib) in &self.fallback {
            // grown boxes can only meet if the true distance is <= sqrt(3) * margin
            if !outside && clearance > SQRT3 * margin.max(0.0) + FALLBACK_SLACK {
                break;
            }
            if self.test_pair(data, ia, ib, margin, grow) {
                any = true;
                if found(Contact {
                    a: self.boxes[ia].id,
                    b: self.boxes[ib].id,
                }) {
                    return true;
                }
            }
        }
        if env.is_empty() {
            return any;
        }
        let first_body = usize::from(self.options.skip_base_vs_environment);
        for (ie, e) in env.iter().enumerate() {
            // spheres against the environment box itself (grown by sqrt(3) margin / 2): tight
            // for the large flat boxes (tables, walls) environments are made of
            let reach = e.half_extents.add_scalar(grow);
            let far = |c: &Vector3<f64>, r: f64| {
                let d = c - e.center;
                let mut out = 0.0;
                for k in 0..3 {
                    let along = e.rotation[(0, k)] * d.x
                        + e.rotation[(1, k)] * d.y
                        + e.rotation[(2, k)] * d.z;
                    let o = along.abs() - reach[k];
                    if o > 0.0 {
                        out += o * o;
                    }
                }
                let rr = r + grow;
                out > rr * rr
            };
            for body in first_body..self.num_bodies() {
                let (s, t) = self.body_range[body];
                if s == t || far(&data.body_center[body], data.body_radius[body]) {
                    continue;
                }
                for ia in s..t {
                    self.ensure(data, ia);
                    let w = &data.world[ia];
                    if far(&w.center, self.box_radius[ia]) {
                        continue;
                    }
                    if intersect_obb_obb(w, e, margin) {
                        any = true;
                        let b = BoxId {
                            body: Body::Environment,
                            index: ie,
                        };
                        if found(Contact {
                            a: self.boxes[ia].id,
                            b,
                        }) {
                            return true;
                        }
                    }
                }
            }
        }
        any
    }
}

/// A sphere holding the boxes (centre of their corners' bounding box, radius to the farthest
/// corner), in the body frame; zero radius for no boxes.
fn body_sphere(boxes: &[ModelBox]) -> (Vector3<f64>, f64) {
    if boxes.is_empty() {
        return (Vector3::zeros(), 0.0);
    }
    let corners: Vec<Vector3<f64>> = boxes.iter().flat_map(|b| b.local.vertices()).collect();
    let (mut lo, mut hi) = (corners[0], corners[0]);
    for c in &corners {
        lo = lo.inf(c);
        hi = hi.sup(c);
    }
    let center = 0.5 * (lo + hi);
    let r = corners
        .iter()
        .map(|c| (c - center).norm())
        .fold(0.0, f64::max);
    (center, r * (1.0 + 1e-12) + 1e-12)
}
