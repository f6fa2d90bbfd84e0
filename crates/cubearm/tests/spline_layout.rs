//! Splines with free inserted knots: through every via-point and free knot, C2, at rest at both
//! ends; the paper's spline refined with knots on itself is the same curve; every derivative
//! w.r.t. the interval lengths and the free positions against central differences.

mod common;

use common::Rng;
use cubearm::planner::refine;
use cubearm::spline::{KnotKind, KnotLayout, Spline, SplineGradient};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn random_spline(rng: &mut Rng, inserted: Vec<usize>, nj: usize) -> (Spline, Vec<f64>) {
    let layout = KnotLayout::new(inserted).unwrap();
    let m = layout.segments();
    let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
    let h: Vec<f64> = (0..layout.knot_count() - 1)
        .map(|_| rng.uniform(0.2, 1.5))
        .collect();
    let free: Vec<f64> = (0..layout.free_count() * nj)
        .map(|_| rng.uniform(-2.0, 2.0))
        .collect();
    let mut x = h.clone();
    x.extend_from_slice(&free);
    (Spline::with_layout(&via, layout, &h, &free).unwrap(), x)
}

fn layout_strategy() -> impl Strategy<Value = (Vec<usize>, usize, u64)> {
    (1usize..5, 1usize..4, any::<u64>()).prop_flat_map(|(m, nj, seed)| {
        (
            proptest::collection::vec(0usize..4, m).prop_map(move |mut v| {
                let last = v.len() - 1;
                v[0] = v[0].max(if last == 0 { 2 } else { 1 });
                v[last] = v[last].max(1);
                v
            }),
            Just(nj),
            Just(seed | 1),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Through every via-point and free knot, C2 at every knot, v = a = 0 at both ends.
    #[test]
    fn interpolates_is_c2_and_rests((inserted, nj, seed) in layout_strategy()) {
        let mut rng = Rng(seed);
        let (s, _) = random_spline(&mut rng, inserted, nj);
        let (t, n) = (s.knot_times().to_vec(), s.knot_count());
        let free = s.free_positions();
        let nf = s.free_count();
        for k in 0..n {
            for j in 0..nj {
                let here = |i: usize, off: f64, o: usize| s.value(i, j, off, o);
                let want = match s.knot_kind(k) {
                    KnotKind::Via(p) => Some(s.via()[(p, j)]),
                    KnotKind::Free(p) => Some(free[j * nf + p]),
                    KnotKind::Virtual => None,
                };
                let left = if k > 0 { Some(k - 1) } else { None };
                let right = if k + 1 < n { Some(k) } else { None };
                for o in 0..3 {
                    let l = left.map(|i| here(i, t[k] - t[i], o));
                    let r = right.map(|i| here(i, 0.0, o));
                    if let (Some(l), Some(r)) = (l, r) {
                        prop_assert!((l - r).abs() <= 1e-8 * (1.0 + l.abs()), "C{o} at knot {k}: {l} vs {r}");
                    }
                    let v = l.or(r).unwrap();
                    if o == 0 {
                        if let Some(w) = want {
                            prop_assert!((v - w).abs() <= 1e-12 * (1.0 + w.abs()), "knot {k}: {v} vs {w}");
                        }
                    } else if k == 0 || k + 1 == n {
                        prop_assert!(v.abs() <= 1e-9, "end knot {k} order {o}: {v}");
                    }
                }
            }
        }
    }

    /// Every local row of SplineGradient and add_partial against central differences of the
    /// rebuilt spline, over all variables x = [h, q_free].
    #[test]
    fn gradients_match_central_differences((inserted, nj, seed) in layout_strategy()) {
        let mut rng = Rng(seed);
        let (s, x) = random_spline(&mut rng, inserted, nj);
        let g = SplineGradient::new(&s);
        let (nh, nf, n) = (s.interval_count(), s.free_count(), s.knot_count());
        prop_assert_eq!(g.n_vars(), x.len());
        let build = |xx: &[f64]| {
            Spline::with_layout(s.via(), s.layout().clone(), &xx[..nh], &xx[nh..]).unwrap()
        };
        let offs: Vec<(usize, f64)> = (0..nh).map(|i| (i, 0.37 * s.h()[i])).collect();
        // the quantities: a_k, q_k, squared jerk per joint, and value(i, s) for orders 0..3
        let quantities = |sp: &Spline| {
            let mut v = Vec::new();
            for j in 0..nj {
                for k in 0..n {
                    v.push(sp.knot_accelerations()[(k, j)]);
                    v.push(sp.knot_positions()[(k, j)]);
                }
                v.push(sp.squared_jerk(j));
                for &(i, off) in &offs {
                    for o in 0..4 {
                        v.push(sp.value(i, j, off, o));
                    }
                }
            }
            v
        };
        let mut ana = Vec::new();
        for j in 0..nj {
            let full = |local: &[f64]| {
                let mut row = vec![0.0; x.len()];
                g.add_local(j, 1.0, local, &mut row);
                row
            };
            for k in 0..n {
                ana.push(full(g.d_acceleration(k, j)));
                // d_position covers the virtual knots; a free knot's position is a variable
                let mut row = full(g.d_position(k, j));
                if let KnotKind::Free(p) = s.knot_kind(k) {
                    row[g.free_column(j, p)] += 1.0;
                }
                ana.push(row);
            }
            ana.push(full(g.d_squared_jerk(j)));
            for &(i, off) in &offs {
                for o in 0..4 {
                    let mut c = [0.0; 4];
                    c[o] = 1.0;
                    let mut row = vec![0.0; x.len()];
                    g.add_partial(&s, i, j, off, c, &mut row);
                    ana.push(row);
                }
            }
        }
        // the offsets stay fixed while x moves: the partials at fixed offset are what the
        // difference quotients see
        for l in 0..x.len() {
            let e = 1e-6 * x[l].abs().max(0.3);
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[l] += e;
            xm[l] -= e;
            let (qp, qm) = (quantities(&build(&xp)), quantities(&build(&xm)));
            for (r, row) in ana.iter().enumerate() {
                let fd = (qp[r] - qm[r]) / (2.0 * e);
                let scale = 1.0 + fd.abs().max(row[l].abs());
                prop_assert!((row[l] - fd).abs() <= 1e-5 * scale,
                    "row {r} col {l} (nh {nh}, nf {nf}): analytic {} vs fd {fd}", row[l]);
            }
        }
    }
}

/// The paper's spline refined with free knots placed on itself (at its own positions, by
/// `planner::refine`) is the same curve: the richer class contains the paper's.
#[test]
fn refining_the_papers_spline_keeps_the_curve() {
    let mut rng = Rng(99);
    for m in 1..6 {
        let nj = 3;
        let via = DMatrix::from_fn(m + 1, nj, |_, _| rng.uniform(-2.0, 2.0));
        let h: Vec<f64> = (0..m + 2).map(|_| rng.uniform(0.2, 1.5)).collect();
        let paper = Spline::new(&via, &h).unwrap();
        let layout = KnotLayout::uniform(m, if m == 1 { 4 } else { 3 }).unwrap();
        let x = refine(&paper, &layout);
        let nh = layout.knot_count() - 1;
        let rich = Spline::with_layout(&via, layout, &x[..nh], &x[nh..]).unwrap();
        assert!((rich.duration() - paper.duration()).abs() < 1e-12);
        let (mut a, mut b) = (vec![0.0; nj], vec![0.0; nj]);
        for c in 0..=200 {
            let t = paper.duration() * c as f64 / 200.0;
            for o in 0..3 {
                paper.derivative_at(o, t, &mut a);
                rich.derivative_at(o, t, &mut b);
                for j in 0..nj {
                    assert!(
                        (a[j] - b[j]).abs() < 1e-9 * (1.0 + a[j].abs()),
                        "m={m} t={t} order {o}: {} vs {}",
                        a[j],
                        b[j]
                    );
                }
            }
        }
    }
}
