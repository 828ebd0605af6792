//! The membrane-ladder model against independent values: MacNeal's closed form (thesis Tables 1.1
//! and 2.2), a closed-form damping ratio, and energy conservation of the state-space model.

use heliotwist::blade::{macneal_twist_per_rev, BladeParams, LadderModel};

fn no_tip(elements: usize) -> BladeParams {
    BladeParams {
        elements,
        tip_mass_kg: 0.0,
        ..BladeParams::thesis()
    }
}

fn clamped_per_rev(params: &BladeParams, count: usize) -> Vec<f64> {
    LadderModel::new(params)
        .clamped_root_modes(count)
        .expect("modes")
        .iter()
        .map(|m| m.freq_per_rev.expect("a spinning blade"))
        .collect()
}

/// Issue 2's convergence targets: without tip mass, the first four clamped modes within 0.5 % of
/// MacNeal at N = 200, the first two within 0.1 % at N = 1000.
#[test]
fn clamped_modes_converge_to_macneal() {
    let mac = macneal_twist_per_rev(4);
    let n200 = clamped_per_rev(&no_tip(200), 4);
    for (k, (f, m)) in n200.iter().zip(&mac).enumerate() {
        let err = (f / m - 1.0).abs();
        assert!(
            err < 0.005,
            "N=200 mode {}: {f} vs {m} ({:.3} %)",
            k + 1,
            100.0 * err
        );
    }
    let n1000 = clamped_per_rev(&no_tip(1000), 2);
    for (k, (f, m)) in n1000.iter().zip(&mac).enumerate() {
        let err = (f / m - 1.0).abs();
        assert!(
            err < 0.001,
            "N=1000 mode {}: {f} vs {m} ({:.4} %)",
            k + 1,
            100.0 * err
        );
    }
}

/// The free-root blade keeps MacNeal's even-n Legendre modes, sqrt(n(n+1)/2 + 1) for n = 0, 2, 4:
/// 1, 2 and sqrt(11) per rev (no tip mass); within 0.1 % at N = 1000.
#[test]
fn free_modes_are_macneal_even_legendre() {
    let modes = LadderModel::new(&no_tip(1000))
        .free_root_modes(3)
        .expect("modes");
    for (m, n) in modes.iter().zip([0.0_f64, 2.0, 4.0]) {
        let exact = (n * (n + 1.0) / 2.0 + 1.0).sqrt();
        let per_rev = m.freq_per_rev.expect("a spinning blade");
        assert!(
            (per_rev / exact - 1.0).abs() < 1e-3,
            "n={n}: {per_rev} vs {exact}"
        );
    }
}

/// Table 2.2's pattern: the discretisation error grows with mode number and shrinks as N grows
/// (the thesis's N = 1000 column is closer to MacNeal than its N = 200 column, mode by mode).
#[test]
fn table_2_2_pattern() {
    let mac = macneal_twist_per_rev(4);
    let err = |n: usize| -> Vec<f64> {
        clamped_per_rev(&no_tip(n), 4)
            .iter()
            .zip(&mac)
            .map(|(f, m)| (f / m - 1.0).abs())
            .collect()
    };
    let (e19, e200, e1000) = (err(19), err(200), err(1000));
    for k in 0..4 {
        assert!(
            e1000[k] < e200[k] && e200[k] < e19[k],
            "mode {}: {e19:?} {e200:?} {e1000:?}",
            k + 1
        );
    }
    for k in 1..4 {
        assert!(
            e200[k] > e200[k - 1],
            "error should grow with mode number: {e200:?}"
        );
    }
}

/// A tip mass adds tension, so it raises every clamped frequency above the no-tip-mass blade's.
#[test]
fn tip_mass_raises_frequencies() {
    let with = clamped_per_rev(
        &BladeParams {
            elements: 200,
            ..BladeParams::thesis()
        },
        4,
    );
    let without = clamped_per_rev(&no_tip(200), 4);
    for (a, b) in with.iter().zip(&without) {
        assert!(a > b, "{a} should exceed {b}");
    }
}

/// Damping of the first clamped mode against a closed form. Without tip mass MacNeal's first mode
/// shape is theta = x / R (Legendre P_1), so first-order perturbation gives
/// zeta = d int(theta_x^2) / (2 omega int(J' theta^2)) = 3 d / (2 omega J' R^2), J' = rho h c^3 / 12,
/// omega = sqrt(2) Omega. At N = 1000 the ladder agrees within 0.5 % (its discretisation error).
#[test]
fn first_mode_damping_matches_closed_form() {
    let p = no_tip(1000);
    let mode = &LadderModel::new(&p).clamped_root_modes(1).expect("modes")[0];
    let j_per_m = p.density_kg_m3 * p.thickness_m * p.chord_m.powi(3) / 12.0;
    let omega = 2f64.sqrt() * p.spin_rate_rad_s;
    let exact = 3.0 * p.damping_n_m2_s_per_rad / (2.0 * omega * j_per_m * p.span_m.powi(2));
    assert!(
        (mode.damping_ratio / exact - 1.0).abs() < 0.005,
        "{} vs {exact}",
        mode.damping_ratio
    );
}

/// With Table 2.1's parameters the first clamped mode's damping is of the order the thesis reports,
/// 0.001 % (1e-5): within a factor of two either way.
#[test]
fn thesis_damping_order() {
    let mode = &LadderModel::new(&BladeParams::thesis())
        .clamped_root_modes(1)
        .expect("modes")[0];
    assert!(
        mode.damping_ratio > 0.5e-5 && mode.damping_ratio < 2e-5,
        "zeta = {}",
        mode.damping_ratio
    );
}

fn rk4_step(
    a: &nalgebra::DMatrix<f64>,
    x: &nalgebra::DVector<f64>,
    h: f64,
) -> nalgebra::DVector<f64> {
    let k1 = a * x;
    let k2 = a * (x + &k1 * (h / 2.0));
    let k3 = a * (x + &k2 * (h / 2.0));
    let k4 = a * (x + &k3 * h);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// With d = 0 the free blade's energy is conserved: RK4 on the state-space A over 20 revolutions,
/// from a linear twist profile, drifts by less than 1e-8 of the energy. RK4 itself loses
/// (omega h)^6 / 72 of a mode's energy per step: at omega_max h = 0.02 and ~2e5 steps that bounds
/// the drift by 1.6e-7 even if all energy sat in the fastest mode; a wrong A (asymmetric K, a
/// stray damping term) drifts by orders of magnitude more. With d > 0 the energy only decreases.
#[test]
fn energy_conserved_without_damping() {
    for damping in [0.0, 2e-4] {
        let p = BladeParams {
            damping_n_m2_s_per_rad: damping,
            ..BladeParams::thesis()
        };
        let model = LadderModel::new(&p);
        let n = model.rungs();
        let ss = model.state_space(6).expect("station");
        let omega_max = model
            .free_root_modes(n)
            .expect("modes")
            .last()
            .expect("a mode")
            .omega_rad_s;
        let h = 0.02 / omega_max;
        let mut x = nalgebra::DVector::zeros(2 * n);
        for i in 0..n {
            x[i] = 0.2 * model.rung_span_m[i] / p.span_m;
        }
        let energy =
            |x: &nalgebra::DVector<f64>| model.energy_j(&x.as_slice()[..n], &x.as_slice()[n..]);
        let e0 = energy(&x);
        let steps = (20.0 * 2.0 * std::f64::consts::PI / p.spin_rate_rad_s / h) as usize;
        let mut prev = e0;
        for _ in 0..steps {
            x = rk4_step(&ss.a, &x, h);
            let e = energy(&x);
            if damping > 0.0 {
                assert!(e <= prev * (1.0 + 1e-12), "energy rose: {prev} -> {e}");
            }
            prev = e;
        }
        if damping == 0.0 {
            assert!((prev / e0 - 1.0).abs() < 1e-8, "drift {}", prev / e0 - 1.0);
        } else {
            assert!(
                prev < e0 * 0.9999,
                "damping should dissipate: {e0} -> {prev}"
            );
        }
    }
}

/// Clamped modes are the zeros of theta_1 / M_root: the determinant of (K - w^2 M) with the root row
/// and column removed vanishes there. Checked independently by the sign change of that determinant
/// (a three-term recurrence) across each computed frequency.
#[test]
fn clamped_modes_are_transfer_function_zeros() {
    let model = LadderModel::new(&BladeParams::thesis());
    let k = model.stiffness();
    let j = &model.rung_inertia_kg_m2;
    let det_sign = |w2: f64| -> f64 {
        // Sturm-like recurrence for det of the trailing tridiagonal block (rungs 2..N+1), scaled.
        let (mut p_prev, mut p) = (1.0_f64, k.diag[1] - w2 * j[1]);
        for ((kd, ji), ko) in k.diag[2..].iter().zip(&j[2..]).zip(&k.off[1..]) {
            let next = (kd - w2 * ji) * p - ko.powi(2) * p_prev;
            let s = next.abs().max(p.abs()).max(1e-300);
            p_prev = p / s;
            p = next / s;
        }
        p.signum()
    };
    for m in model.clamped_root_modes(5).expect("modes") {
        let w2 = m.omega_rad_s.powi(2);
        assert_ne!(
            det_sign(w2 * (1.0 - 1e-6)),
            det_sign(w2 * (1.0 + 1e-6)),
            "mode {}",
            m.mode
        );
    }
}
