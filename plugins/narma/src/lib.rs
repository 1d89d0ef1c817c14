//! `narma`: the NARMA emulation targets of the paper (Torres, Nakajima &
//! Godage 2018; see docs/method.md). Driven by the same input stream u_k as the body,
//! it produces the nine targets NARMA2, NARMA3, ..., NARMA10 that the
//! readout is trained to reproduce.
//!
//! With ν_k = scale · (u_k − a)/(b − a), the input range [a, b] =
//! `u_range` (default [0, 1], so ν_k = scale · u_k) mapped onto [0, scale]:
//!   NARMA2: y_k = 0.4 y_{k−1} + 0.4 y_{k−1} y_{k−2} + 0.6 ν_k³ + 0.1
//!   NARMAn: y_k = 0.3 y_{k−1} + 0.05 y_{k−1} Σ_{j=0}^{n−1} y_{k−j−1}
//!                 + 1.5 ν_{k−n+1} ν_k + 0.1
//! y and ν before the first step are zero.
//!
//! The paper scales the NARMA input "from [−1, 1] to [0, 0.2]". With the
//! inputs u ∈ [0, 1] the default reads that as ν ∈ [0, 0.2]; read
//! literally, the map of [−1, 1] onto [0, 0.2] applied to u ∈ [0, 1] gives
//! ν ∈ [0.1, 0.2] (issue 24): `u_range = [-1, 1]`. A parameter, so a
//! scenario grid can compare the two readings
//! (`"task.0.parameters.u_range" = [[0.0, 1.0], [-1.0, 1.0]]`).

use physrc_abi::{Causality, Component, ComponentInfo, Role, Values, Variable};

const SCALE: u32 = 0;
const U: u32 = 1;
/// Value reference of output NARMA2; NARMA(i+2) is `Y + i`.
const Y: u32 = 2;

/// NARMA2 plus NARMA3..=NARMA10.
const TASKS: usize = 9;
/// The input range mapped onto [0, scale]; after the outputs, so the
/// value references of earlier versions stay.
const U_RANGE: u32 = Y + TASKS as u32;
/// The longest history any task reads (NARMA10: y_{k−1..k−10}, ν_{k−9..k}).
const HIST: usize = 10;

/// NARMA order of output index `i`.
fn order(i: usize) -> usize {
    i + 2
}

pub struct Narma {
    /// u_range[0], the input mapped to ν = 0.
    u_low: f64,
    /// scale / (u_range[1] − u_range[0]).
    gain: f64,
    /// nu[j] = ν_{k−j} after the step that consumed u_k.
    nu: [f64; HIST],
    /// y[i][j] = y_{k−j} of task i (j = 0 is the current output).
    y: [[f64; HIST]; TASKS],
}

impl Narma {
    /// One step of every task given the current ν history (nu[0] = ν_k) and
    /// y history (y[i][j] = y_{k−1−j}); returns y_k per task.
    fn next(nu: &[f64; HIST], y: &[[f64; HIST]; TASKS]) -> [f64; TASKS] {
        let mut out = [0.0; TASKS];
        let h = &y[0];
        out[0] = 0.4 * h[0] + 0.4 * h[0] * h[1] + 0.6 * nu[0].powi(3) + 0.1;
        for (i, o) in out.iter_mut().enumerate().skip(1) {
            let n = order(i);
            let h = &y[i];
            let sum: f64 = h[..n].iter().sum();
            *o = 0.3 * h[0] + 0.05 * h[0] * sum + 1.5 * nu[n - 1] * nu[0] + 0.1;
        }
        out
    }
}

impl Component for Narma {
    fn info() -> ComponentInfo {
        ComponentInfo {
            id: "narma".into(),
            name: "NARMA targets".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            description: "NARMA emulation targets NARMA2, NARMA3, ..., NARMA10 (one scalar output \
                          each, named so), driven by nu_k = scale * (u_k - a)/(b - a) with \
                          [a, b] = u_range (default [0, 1]: nu_k = scale * u_k). Alignment: each \
                          do_step consumes the current input u_k, and afterwards each holds y_k, the \
                          target paired with input u_k (NARMA2 uses nu_k^3, NARMAn uses \
                          nu_{k-n+1} nu_k). One do_step is one timestep whatever h is. History \
                          before the first step is zero."
                .into(),
            role: Role::Task,
            deterministic: true,
            variables: std::iter::once(
                Variable::f64("scale", SCALE, Causality::Parameter, 0.2).describe(
                    "nu_k = scale * u_k; 0.2 maps u in [0, 1] to the paper's [0, 0.2], which \
                     keeps NARMA10 stable",
                ),
            )
            .chain(std::iter::once(
                Variable::f64("u", U, Causality::Input, 0.0).describe("input sample u_k"),
            ))
            .chain((0..TASKS).map(|i| {
                let n = order(i);
                Variable::f64(&format!("NARMA{n}"), Y + i as u32, Causality::Output, 0.0)
                    .describe(&format!("the NARMA{n} target after consuming u_k"))
            }))
            .chain(std::iter::once(
                Variable::f64s("u_range", U_RANGE, Causality::Parameter, &[0.0, 1.0]).describe(
                    "[a, b]: the input range mapped linearly onto [0, scale] (a < b); the \
                     default [0, 1] with u in [0, 1] gives nu in [0, scale]; [-1, 1], the \
                     paper's 'scaled from [-1, 1] to [0, 0.2]' read literally, gives nu in \
                     [scale/2, scale]",
                ),
            ))
            .collect(),
        }
    }

    fn build(params: &Values, _start_time: f64) -> Result<Self, String> {
        let scale = params.f64(SCALE);
        if !scale.is_finite() {
            return Err(format!("parameter 'scale' must be finite, got {scale}"));
        }
        let (a, b) = match params.f64s(U_RANGE) {
            [a, b] => (*a, *b),
            other => {
                return Err(format!(
                    "parameter 'u_range' must have 2 elements, got {}",
                    other.len()
                ))
            }
        };
        let gain = scale / (b - a);
        if !(a.is_finite() && b.is_finite() && a < b && gain.is_finite()) {
            return Err(format!(
                "parameter 'u_range' must be finite [a, b] with a < b, got [{a}, {b}]"
            ));
        }
        Ok(Narma {
            u_low: a,
            gain,
            nu: [0.0; HIST],
            y: [[0.0; HIST]; TASKS],
        })
    }

    fn step(&mut self, vars: &Values, _t: f64, _h: f64) -> Result<(), String> {
        let mut nu = self.nu;
        nu.copy_within(..HIST - 1, 1);
        // With the default range this is scale · u_k to the last bit
        // (gain = scale / 1, u_low = 0).
        nu[0] = self.gain * (vars.f64(U) - self.u_low);
        let y = Narma::next(&nu, &self.y);
        // NARMA diverges for too large inputs (large `scale`); report it and
        // leave the state as it was, so a DISCARD leaves a consistent
        // instance behind.
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "NARMA{} diverged (y = {}); reduce 'scale'",
                order(i),
                y[i]
            ));
        }
        self.nu = nu;
        for (hist, new) in self.y.iter_mut().zip(y) {
            hist.copy_within(..HIST - 1, 1);
            hist[0] = new;
        }
        Ok(())
    }

    fn write_outputs(&self, vars: &mut Values) {
        for (i, hist) in self.y.iter().enumerate() {
            vars.f64s_mut(Y + i as u32)[0] = hist[0];
        }
    }

    fn supports_state() -> bool {
        true
    }

    /// Layout: ν history (10), then each task's y history (9 × 10).
    fn save_state(&self, out: &mut Vec<f64>) -> bool {
        out.extend_from_slice(&self.nu);
        self.y.iter().for_each(|h| out.extend_from_slice(h));
        true
    }

    fn load_state(&mut self, state: &[f64]) -> Result<(), String> {
        let want = HIST * (1 + TASKS);
        if state.len() != want {
            return Err(format!("state has {} values, expected {want}", state.len()));
        }
        if state.iter().any(|v| !v.is_finite()) {
            return Err("state holds non-finite values".into());
        }
        let mut chunks = state.chunks_exact(HIST);
        self.nu
            .copy_from_slice(chunks.next().expect("length checked"));
        for (hist, chunk) in self.y.iter_mut().zip(chunks) {
            hist.copy_from_slice(chunk);
        }
        Ok(())
    }
}

physrc_abi::export_components!(Narma);

#[cfg(test)]
mod tests {
    use super::*;
    use physrc_abi::Layout;
    use std::sync::Arc;

    /// NARMA2..NARMA10 in order.
    fn outputs(v: &Values) -> Vec<f64> {
        (0..TASKS).map(|i| v.f64(Y + i as u32)).collect()
    }

    fn values(scale: f64) -> Values {
        let layout = Arc::new(Layout::new(&Narma::info().variables));
        let mut v = layout.start_values();
        v.f64s_mut(SCALE)[0] = scale;
        v
    }

    /// Outputs after each step for the input sequence `u`.
    fn run(scale: f64, u: &[f64]) -> Vec<Vec<f64>> {
        let mut v = values(scale);
        let mut c = Narma::build(&v, 0.0).unwrap();
        u.iter()
            .map(|&uk| {
                v.f64s_mut(U)[0] = uk;
                c.step(&v, 0.0, 1.0).unwrap();
                c.write_outputs(&mut v);
                outputs(&v)
            })
            .collect()
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-15 * b.abs().max(1.0)
    }

    #[test]
    fn narma2_and_narma3_by_hand() {
        // u = 1, 0.5, 0.25 → ν = 0.2, 0.1, 0.05.
        let y = run(0.2, &[1.0, 0.5, 0.25]);
        // NARMA2: y0 = 0.6·0.2³ + 0.1; y1 = 0.4·y0 + 0.6·0.1³ + 0.1;
        // y2 = 0.4·y1 + 0.4·y1·y0 + 0.6·0.05³ + 0.1.
        assert!(close(y[0][0], 0.1048));
        assert!(close(y[1][0], 0.14252));
        assert!(close(y[2][0], 0.1630574384));
        // NARMA3: y0 = 0.1 (ν_{−2} = 0); y1 = 0.3·0.1 + 0.05·0.1·0.1 + 0.1;
        // y2 = 0.3·y1 + 0.05·y1·(y1 + y0) + 1.5·ν0·ν2 + 0.1.
        assert!(close(y[0][1], 0.1));
        assert!(close(y[1][1], 0.1305));
        assert!(close(y[2][1], 0.1556540125));
    }

    /// The formulas written out with absolute indices, as a reference.
    fn reference(scale: f64, u: &[f64]) -> Vec<[f64; TASKS]> {
        let nu: Vec<f64> = u.iter().map(|x| scale * x).collect();
        let at = |v: &[f64], i: isize| if i < 0 { 0.0 } else { v[i as usize] };
        let mut ys = vec![vec![0.0; u.len()]; TASKS];
        for k in 0..u.len() as isize {
            let y2 = &ys[0];
            let v = 0.4 * at(y2, k - 1)
                + 0.4 * at(y2, k - 1) * at(y2, k - 2)
                + 0.6 * at(&nu, k).powi(3)
                + 0.1;
            ys[0][k as usize] = v;
            for n in 3..=10 {
                let y = &ys[n - 2];
                let sum: f64 = (0..n as isize).map(|j| at(y, k - j - 1)).sum();
                let v = 0.3 * at(y, k - 1)
                    + 0.05 * at(y, k - 1) * sum
                    + 1.5 * at(&nu, k - n as isize + 1) * at(&nu, k)
                    + 0.1;
                ys[n - 2][k as usize] = v;
            }
        }
        (0..u.len())
            .map(|k| std::array::from_fn(|i| ys[i][k]))
            .collect()
    }

    /// A fixed pseudo-random input in [0, 1) (a linear congruential map; the
    /// test only needs variety, not quality).
    fn inputs(n: usize) -> Vec<f64> {
        let mut s: u64 = 12345;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    #[test]
    fn matches_reference_for_every_order() {
        let u = inputs(3000);
        let got = run(0.2, &u);
        let want = reference(0.2, &u);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            for i in 0..TASKS {
                assert!(close(g[i], w[i]), "k = {k}, NARMA{}", order(i));
            }
        }
        // With the paper's scaling every task stays bounded.
        assert!(got.iter().flatten().all(|v| (0.0..1.0).contains(v)));
    }

    #[test]
    fn snapshot_round_trip() {
        let u = inputs(200);
        let mut v = values(0.2);
        let mut a = Narma::build(&v, 0.0).unwrap();
        for &uk in &u[..100] {
            v.f64s_mut(U)[0] = uk;
            a.step(&v, 0.0, 1.0).unwrap();
        }
        let mut snap = Vec::new();
        assert!(a.save_state(&mut snap));
        let mut b = Narma::build(&v, 0.0).unwrap();
        b.load_state(&snap).unwrap();
        let mut w = v.clone();
        for &uk in &u[100..] {
            v.f64s_mut(U)[0] = uk;
            w.f64s_mut(U)[0] = uk;
            a.step(&v, 0.0, 1.0).unwrap();
            b.step(&w, 0.0, 1.0).unwrap();
            a.write_outputs(&mut v);
            b.write_outputs(&mut w);
            assert_eq!(outputs(&v), outputs(&w));
        }
        assert!(b.load_state(&snap[1..]).is_err());
    }

    #[test]
    fn the_input_range_maps_onto_zero_to_scale() {
        let u = inputs(500);
        // The default range is ν = scale · u to the last bit.
        let mut v = values(0.2);
        assert_eq!(v.f64s(U_RANGE), &[0.0, 1.0]);
        let c = Narma::build(&v, 0.0).unwrap();
        assert_eq!((c.u_low, c.gain), (0.0, 0.2));
        // [−1, 1] onto [0, 0.2]: u ∈ [0, 1] gives ν = 0.1 + 0.1 u ∈ [0.1, 0.2].
        v.f64s_mut(U_RANGE).copy_from_slice(&[-1.0, 1.0]);
        let mut c = Narma::build(&v, 0.0).unwrap();
        let mut got = Vec::new();
        for &uk in &u {
            v.f64s_mut(U)[0] = uk;
            c.step(&v, 0.0, 1.0).unwrap();
            c.write_outputs(&mut v);
            got.push(outputs(&v));
            assert!((0.1..=0.2).contains(&c.nu[0]), "ν = {}", c.nu[0]);
        }
        let shifted: Vec<f64> = u.iter().map(|x| 0.5 + 0.5 * x).collect();
        let want = reference(0.2, &shifted);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            for i in 0..TASKS {
                assert!(close(g[i], w[i]), "k = {k}, NARMA{}", order(i));
            }
        }
        for bad in [
            [1.0, 1.0],
            [1.0, 0.0],
            [f64::NAN, 1.0],
            [0.0, f64::INFINITY],
        ] {
            v.f64s_mut(U_RANGE).copy_from_slice(&bad);
            let e = Narma::build(&v, 0.0).err().unwrap();
            assert!(e.contains("'u_range'"), "{e}");
        }
    }

    #[test]
    fn divergence_is_reported_and_state_kept() {
        let mut v = values(1e200);
        let mut c = Narma::build(&v, 0.0).unwrap();
        v.f64s_mut(U)[0] = 1.0;
        let err = c.step(&v, 0.0, 1.0).unwrap_err();
        assert!(err.contains("NARMA2"), "{err}");
        let mut snap = Vec::new();
        c.save_state(&mut snap);
        assert!(snap.iter().all(|&x| x == 0.0));
        assert!(Narma::build(&values(f64::NAN), 0.0)
            .err()
            .unwrap()
            .contains("'scale'"));
    }
}
