//! The paired significance test of a comparison: the exact McNemar test on
//! per-instance success. Only discordant pairs count: `b` instances pass in A
//! and fail in B, `c` fail in A and pass in B; under the null hypothesis each
//! discordant pair goes either way with probability ½, so the two-sided
//! p-value is `min(1, 2 · P[X ≤ min(b, c)])` for `X ~ Binomial(b + c, ½)`.

use serde::{Deserialize, Serialize};

/// The result of the exact McNemar test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McNemar {
    /// Pass in A, fail in B (broken).
    pub b: u64,
    /// Fail in A, pass in B (fixed).
    pub c: u64,
    /// Two-sided exact p-value (1 when there are no discordant pairs).
    pub p_value: f64,
}

/// The exact two-sided McNemar test for `b` and `c` discordant pairs.
pub fn mcnemar_exact(b: u64, c: u64) -> McNemar {
    let n = b + c;
    let k = b.min(c);
    // Sum C(n, i) / 2^n for i in 0..=k, in log space (n may be in the thousands).
    let ln_half_n = n as f64 * 0.5f64.ln();
    let mut ln_choose = 0.0f64; // ln C(n, 0)
    let mut tail = 0.0f64;
    for i in 0..=k {
        if i > 0 {
            ln_choose += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        tail += (ln_choose + ln_half_n).exp();
    }
    McNemar {
        b,
        c,
        p_value: (2.0 * tail).min(1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(b: u64, c: u64) -> f64 {
        mcnemar_exact(b, c).p_value
    }

    #[test]
    fn known_cases() {
        // No discordant pairs, or a perfect tie of one each: no evidence at all.
        assert_eq!(p(0, 0), 1.0);
        assert_eq!(p(1, 1), 1.0);
        // 0 vs 5: 2 / 2^5.
        assert!((p(0, 5) - 0.0625).abs() < 1e-12);
        // 1 vs 9: 2 · (1 + 10) / 2^10 = 22/1024.
        assert!((p(1, 9) - 22.0 / 1024.0).abs() < 1e-12);
        // Symmetric in b and c.
        assert_eq!(p(9, 1), p(1, 9));
        // 2 vs 8: 2 · (1 + 10 + 45) / 1024 = 0.109375 (R: mcnemar.exact / binom.test).
        assert!((p(2, 8) - 0.109375).abs() < 1e-12);
        // 10 vs 25: binom.test(10, 35)$p.value = 0.0166738...
        assert!((p(10, 25) - 0.016_673_848).abs() < 1e-9, "{}", p(10, 25));
    }

    #[test]
    fn large_counts_do_not_underflow_or_exceed_one() {
        let v = p(500, 520);
        assert!(v > 0.5 && v <= 1.0, "{v}");
        assert!(p(0, 1200) < 1e-300);
        assert!(p(600, 600) <= 1.0);
    }
}
