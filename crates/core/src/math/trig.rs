//! `sin_cos` for joint angles: one Cody–Waite reduction by π/2 and the fdlibm (musl/libm)
//! minimax kernels, inlined and branch-light. Arguments beyond ±1e5 rad (never a joint angle)
//! fall back to libm's full reduction. Accurate to a couple of ulp (tested against std).

// fdlibm kernel coefficients (as in libm's k_sin.rs / k_cos.rs / rem_pio2.rs), written with
// their published digits.
const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// 1.5 · 2⁵²: adding and subtracting rounds to the nearest integer without a libm call.
const TO_INT: f64 = 6_755_399_441_055_744.0;

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() >= 1e5 || x.is_nan() {
        return libm::sincos(x);
    }
    kernel(x)
}

/// `(sin x, cos x)` of every lane (zero-padded joint vectors): the branch-free kernel on all
/// lanes at once, so the compiler can vectorise it; identical to [`sin_cos`] lane by lane.
#[inline(always)]
pub fn sin_cos_lanes<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    if x.iter().any(|v| v.abs() >= 1e5 || v.is_nan()) {
        for ((si, ci), &xi) in s.iter_mut().zip(&mut c).zip(x) {
            (*si, *ci) = sin_cos(xi);
        }
        return (s, c);
    }
    for ((si, ci), &xi) in s.iter_mut().zip(&mut c).zip(x) {
        (*si, *ci) = kernel(xi);
    }
    (s, c)
}

/// The reduction and both kernels for `|x| < 1e5`, without branches: the quadrant comes from
/// the low bits of the rounding constant's sum (`x·2/π + 1.5·2⁵²` holds `2⁵¹ + k` in its
/// mantissa), and the quadrant's swap and signs are applied with bit masks.
#[inline(always)]
fn kernel(x: f64) -> (f64, f64) {
    let kf = x * INV_PIO2 + TO_INT;
    let quadrant = kf.to_bits();
    let k = kf - TO_INT;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let z = r * r;
    let w = z * z;
    let sr = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let s = r + r * z * (S1 + z * sr);
    let cr = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_m = 1.0 - hz;
    let c = one_m + (((1.0 - one_m) - hz) + z * cr);
    // Quadrant k mod 4: 0 → (s, c), 1 → (c, −s), 2 → (−s, −c), 3 → (−c, s).
    let swap = (quadrant & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let a = (cb & swap) | (sb & !swap);
    let b = (sb & swap) | (cb & !swap);
    let sign_a = (quadrant & 2) << 62;
    let sign_b = (quadrant.wrapping_add(1) & 2) << 62;
    (f64::from_bits(a ^ sign_a), f64::from_bits(b ^ sign_b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            6.0,
            1e5,
            1e9,
        ] {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 4e-16, "worst abs error {worst:e}");
        // The lanes give bit for bit what the scalar function gives, on both paths.
        let mut x = -12.0;
        while x < 12.0 {
            let v = [x, -x, 0.5 * x, x + 1e-9, 3.0 * x, 0.0, -0.0, x * x];
            let (s, c) = sin_cos_lanes(&v);
            for (i, &xi) in v.iter().enumerate() {
                let (si, ci) = sin_cos(xi);
                assert_eq!(
                    (s[i].to_bits(), c[i].to_bits()),
                    (si.to_bits(), ci.to_bits()),
                    "{xi}"
                );
            }
            x += 0.013_7;
        }
        let (s, c) = sin_cos_lanes(&[1e6, 0.3]);
        assert_eq!((s[1], c[1]), sin_cos(0.3));
        assert_eq!((s[0], c[0]), libm::sincos(1e6));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}
