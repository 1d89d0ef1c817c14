//! The two Rosenbrock–W tableaus the integrator uses, in the transformed
//! form the stepper evaluates: ROS34PW2 for the hold, W6S4OS for the window
//! after an input jump (see `integrator`). Coefficients only; no state.

/// Most stages of a tableau here.
pub const MAX_STAGES: usize = 6;

/// Rosenbrock–W tableau in transformed form (Hairer & Wanner IV.7):
/// (1/(hγ) − A) u_i = f(y + Σ a_ij u_j) + Σ (c_ij / h) u_j, y⁺ = y + Σ m_i u_i,
/// local error estimate Σ e_i u_i.
#[derive(Clone, Copy, Debug)]
pub struct RosenbrockW {
    pub(crate) stages: usize,
    pub(crate) gamma: f64,
    pub(crate) a: [[f64; MAX_STAGES]; MAX_STAGES],
    pub(crate) c: [[f64; MAX_STAGES]; MAX_STAGES],
    pub(crate) m: [f64; MAX_STAGES],
    pub(crate) e: [f64; MAX_STAGES],
    /// Stage times as fractions of h (Y_i is the state at t + θ_i h): what
    /// the method gives time as a component with derivative 1 and a zero
    /// Jacobian column, which a W-method allows.
    pub(crate) theta: [f64; MAX_STAGES],
    /// Power of h the error estimate scales with (embedded order + 1): the
    /// step controller's exponent is −1/`est_order`, except in the
    /// integrator's window after a jump.
    pub(crate) est_order: u32,
}

impl RosenbrockW {
    /// From the standard coefficients α (strictly lower), Γ (lower, diagonal γ),
    /// weights b and embedded weights b̂.
    pub fn from_standard(
        stages: usize,
        alpha: &[[f64; MAX_STAGES]; MAX_STAGES],
        gam: &[[f64; MAX_STAGES]; MAX_STAGES],
        b: &[f64; MAX_STAGES],
        b_hat: &[f64; MAX_STAGES],
    ) -> Self {
        let s = stages;
        // Γ⁻¹ by forward substitution (lower triangular).
        let mut gi = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            gi[i][i] = 1.0 / gam[i][i];
            for j in 0..i {
                let acc: f64 = (j..i).map(|k| gam[i][k] * gi[k][j]).sum();
                gi[i][j] = -acc / gam[i][i];
            }
        }
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut m = [0.0; MAX_STAGES];
        let mut e = [0.0; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                a[i][j] = (0..s).map(|k| alpha[i][k] * gi[k][j]).sum();
                c[i][j] = -gi[i][j];
            }
        }
        for j in 0..s {
            m[j] = (0..s).map(|i| b[i] * gi[i][j]).sum();
            e[j] = m[j] - (0..s).map(|i| b_hat[i] * gi[i][j]).sum::<f64>();
        }
        Self {
            stages,
            gamma: gam[0][0],
            a,
            c,
            m,
            e,
            theta: [0.0; MAX_STAGES],
            est_order: 3,
        }
        .with_stage_times()
    }

    /// Fills in θ from the transformed coefficients: u_i of the time
    /// component is hγ(1 + Σ (c_ij/h) u_j), and θ_i h = Σ a_ij u_j.
    fn with_stage_times(mut self) -> Self {
        let mut u = [0.0; MAX_STAGES];
        for i in 0..self.stages {
            self.theta[i] = (0..i).map(|j| self.a[i][j] * u[j]).sum();
            u[i] = self.gamma * (1.0 + (0..i).map(|j| self.c[i][j] * u[j]).sum::<f64>());
        }
        self
    }

    /// ROS34PW2 (Rang & Angermann 2005): order 3 (also as W-method), L-stable,
    /// stiffly accurate; embedded order 2. Coefficients as published.
    #[allow(clippy::excessive_precision)]
    pub fn ros34pw2() -> Self {
        let g = 4.358_665_215_084_590e-1;
        let mut alpha = [[0.0; MAX_STAGES]; MAX_STAGES];
        alpha[1][0] = 8.717_330_430_169_180e-1;
        alpha[2][..2].copy_from_slice(&[8.445_706_001_536_942e-1, -1.129_906_423_648_418e-1]);
        alpha[3][2] = 1.0;
        let mut gam = [[0.0; MAX_STAGES]; MAX_STAGES];
        gam[0][0] = g;
        gam[1][..2].copy_from_slice(&[-8.717_330_430_169_180e-1, g]);
        gam[2][..3].copy_from_slice(&[-9.033_805_701_304_408e-1, 5.418_067_238_809_533e-2, g]);
        gam[3][..4].copy_from_slice(&[
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_515,
            5.452_602_553_351_021e-1,
            g,
        ]);
        let b = [
            2.421_238_070_609_535e-1,
            -1.223_250_583_904_515,
            1.545_260_255_335_102,
            g,
            0.0,
            0.0,
        ];
        let b_hat = [
            3.781_090_314_581_937e-1,
            -9.604_229_221_242_318e-2,
            0.5,
            2.179_332_607_542_295e-1,
            0.0,
            0.0,
        ];
        Self::from_standard(4, &alpha, &gam, &b, &b_hat)
    }

    /// W6S4OS (Rahunanthan & Stanescu, "High-order W-methods", 2010): 6
    /// stages, order 4 for *any* Jacobian approximation, L-stable (R(∞) = 0
    /// to round-off), γ = 1/4, in transformed form. The coefficients come
    /// without an embedded solution; ours (an error estimate scaling with h⁴) is the one
    /// free direction the W-order-3 conditions leave: those 8 conditions on the
    /// 6 standard weights b̂ have rank 5, so b̂ = b + t·n with n their unit null
    /// vector, and the transformed error weights are e = t·nΓ⁻¹ (t = 1; the
    /// scale of t only rescales the tolerance). The tests check the orders with
    /// a wrong Jacobian: 4 for the solution, h⁴ for the estimate.
    #[allow(clippy::excessive_precision)]
    pub fn w6s4os() -> Self {
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        a[1][0] = 0.581_238_340_711_500_8;
        a[2][..2].copy_from_slice(&[0.903_962_441_371_467_0, 1.861_519_155_534_501_0]);
        a[3][..3].copy_from_slice(&[
            2.076_579_719_675_000_0,
            0.188_425_538_141_479_6,
            1.870_158_967_491_032_0,
        ]);
        a[4][..4].copy_from_slice(&[
            4.435_550_638_484_312_0,
            5.457_181_798_610_189_0,
            4.616_350_788_068_930_0,
            3.118_111_952_402_361_0,
        ]);
        a[5][..5].copy_from_slice(&[
            10.791_701_698_483_26,
            -10.056_915_225_841_31,
            14.995_644_854_284_19,
            5.274_339_954_390_943_0,
            1.429_730_871_261_190_0,
        ]);
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        c[1][0] = -2.661_294_105_131_369;
        c[2][0] = -3.128_450_202_373_838;
        c[3][..3].copy_from_slice(&[
            -6.920_335_474_535_658,
            -1.202_675_288_266_817,
            -9.733_561_811_413_620,
        ]);
        c[4][..4].copy_from_slice(&[
            -28.095_306_291_026_95,
            20.371_262_954_793_77,
            -41.043_752_753_028_69,
            -19.663_731_756_208_95,
        ]);
        c[5][..5].copy_from_slice(&[
            9.799_818_678_097_400_0,
            11.935_792_886_603_18,
            3.673_874_929_013_201_0,
            14.807_828_541_095_50,
            0.831_858_399_869_068_0,
        ]);
        let m = [
            6.456_217_074_653_235_0,
            -4.853_141_317_768_053,
            9.765_318_334_069_260_0,
            2.081_084_177_278_723_0,
            0.660_393_686_635_241_7,
            0.6,
        ];
        let e = [
            0.077_094_866_062_258_8,
            0.332_417_643_362_937,
            0.489_861_983_834_413_7,
            0.183_153_135_862_551,
            0.325_058_096_464_795_66,
            0.248_397_480_985_932_48,
        ];
        Self {
            stages: 6,
            gamma: 0.25,
            a,
            c,
            m,
            e,
            theta: [0.0; MAX_STAGES],
            est_order: 4,
        }
        .with_stage_times()
    }

    /// Number of stages (= evaluations of f per step).
    pub fn stages(&self) -> usize {
        self.stages
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transformed_weights_are_consistent() {
        // Stiffly accurate: the last stage's transformed weight is 1, and the
        // embedded method is consistent (Σ b̂ = 1 ⇒ error weights annihilate
        // a constant-rate solution; checked through the orders in `stepper`).
        let rw = RosenbrockW::ros34pw2();
        assert!((rw.m[3] - 1.0).abs() < 1e-12, "{:?}", rw.m);
        assert!(rw.e.iter().any(|&x| x.abs() > 1e-3));
        // The stage times from the transformed form are the row sums of the
        // published α: 0, α₂₁, α₃₁ + α₃₂, α₄₃.
        let alpha = [
            0.0,
            0.871_733_043_016_918,
            0.844_570_600_153_694_2 - 0.112_990_642_364_841_8,
            1.0,
        ];
        for i in 0..4 {
            assert!(
                (rw.theta[i] - alpha[i]).abs() < 1e-14,
                "stage {i}: {:?}",
                rw.theta
            );
        }
        // W6S4OS is given in transformed form only: its stage times (0, 0.145,
        // 0.382, 0.637, 0.756, 0.927) lie in the step, in order.
        let w6 = RosenbrockW::w6s4os();
        assert!(w6.theta[0] == 0.0 && w6.theta[5] < 1.0, "{:?}", w6.theta);
        assert!(
            w6.theta[..6].windows(2).all(|p| p[0] < p[1]),
            "{:?}",
            w6.theta
        );
    }
}
