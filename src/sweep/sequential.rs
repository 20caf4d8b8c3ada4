//! The stopping rule: after each batch (a "look"), an arm is compared with
//! the baseline on the instances both answered so far by the exact McNemar
//! test (`session::stats`): `b` instances the arm broke (baseline pass, arm
//! fail), `c` it fixed. The one-sided p-value that the arm is worse is
//! `P[X ≥ b]` for `X ~ Binomial(b + c, ½)`, which is half the two-sided
//! exact p-value when `b > c` (the test is symmetric). The arm stops as
//! clearly worse at look `k` when that p-value is at most the look's
//! nominal level `α_k`; with `stop_better`, likewise clearly better with
//! `c > b`.
//!
//! The levels come from an alpha-spending function `α(t)` of the planned
//! information fraction `t_k` (instances answered at look `k` / instances
//! of the sweep): `α_k = α(t_k) − α(t_{k−1})`, so `Σ α_k = α`. Each look's
//! exact conditional test is valid at its level, so by the union bound the
//! chance that an arm no worse than the baseline is ever stopped as worse
//! is at most `α` — whatever the correlation between looks (conservative:
//! the looks are positively correlated, so the real rate is lower).
//! Spending functions: `bonferroni` (`α·k/K`, an equal split over the `K`
//! looks), `pocock` (Lan–DeMets Pocock type `α·ln(1 + (e − 1)·t)`: spends
//! early, stops bad arms soonest) and `obrien-fleming` (Lan–DeMets
//! O'Brien–Fleming type `2 − 2Φ(z_{α/2}/√t)`, scaled so `α(1) = α`: spends
//! late). `tests/sweep.rs` measures the false-stop rate by simulation.

use crate::session::stats::mcnemar_exact;
use serde::{Deserialize, Serialize};

/// How the error level is spent over the looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Rule {
    Bonferroni,
    #[default]
    Pocock,
    #[serde(rename = "obrien-fleming")]
    OBrienFleming,
}

impl Rule {
    pub fn name(self) -> &'static str {
        match self {
            Rule::Bonferroni => "bonferroni",
            Rule::Pocock => "pocock",
            Rule::OBrienFleming => "obrien-fleming",
        }
    }
}

/// Why an arm stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Worse,
    Better,
}

/// A stop: the look, the counts and the test that decided it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    pub verdict: Verdict,
    /// 1-based look.
    pub look: usize,
    /// Broken (baseline pass, arm fail) and fixed (baseline fail, arm pass) so far.
    pub broken: u64,
    pub fixed: u64,
    /// The one-sided exact p-value and the look's nominal level.
    pub p_value: f64,
    pub level: f64,
}

/// A sequential design: the error levels and the planned looks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Design {
    /// The chance of stopping an arm that is no worse as worse, at most.
    pub alpha: f64,
    pub rule: Rule,
    /// Instances answered at each look (cumulative, increasing; the last is all).
    pub looks: Vec<usize>,
    /// Also stop an arm that is clearly better (at the same `alpha`).
    pub stop_better: bool,
}

impl Design {
    /// Looks after every `batch` of `total` instances.
    pub fn batches(
        alpha: f64,
        rule: Rule,
        total: usize,
        batch: usize,
        stop_better: bool,
    ) -> Design {
        let batch = batch.max(1);
        let looks = (1..=total.div_ceil(batch))
            .map(|k| (k * batch).min(total))
            .collect();
        Design {
            alpha,
            rule,
            looks,
            stop_better,
        }
    }

    /// The spending function at information fraction `t` (`α(0) = 0`, `α(1) = alpha`).
    fn spent(&self, look: usize) -> f64 {
        if look == 0 {
            return 0.0;
        }
        let total = *self.looks.last().unwrap_or(&1) as f64;
        let t = (self.looks[look - 1] as f64 / total).clamp(0.0, 1.0);
        let a = self.alpha;
        match self.rule {
            Rule::Bonferroni => a * look as f64 / self.looks.len() as f64,
            Rule::Pocock => a * (1.0 + (std::f64::consts::E - 1.0) * t).ln(),
            Rule::OBrienFleming => {
                let z = normal_quantile(1.0 - a / 2.0);
                let g = |t: f64| {
                    if t <= 0.0 {
                        0.0
                    } else {
                        2.0 - 2.0 * normal_cdf(z / t.sqrt())
                    }
                };
                a * g(t) / g(1.0)
            }
        }
    }

    /// The nominal level of look `look` (1-based).
    pub fn level(&self, look: usize) -> f64 {
        (self.spent(look) - self.spent(look - 1)).max(0.0)
    }

    /// The decision at look `look` with `broken` and `fixed` discordant pairs so far.
    pub fn decide(&self, look: usize, broken: u64, fixed: u64) -> Option<Stop> {
        let level = self.level(look);
        let one_sided = mcnemar_exact(broken, fixed).p_value / 2.0;
        let stop = |verdict| Stop {
            verdict,
            look,
            broken,
            fixed,
            p_value: one_sided,
            level,
        };
        if broken > fixed && one_sided <= level {
            return Some(stop(Verdict::Worse));
        }
        if self.stop_better && fixed > broken && one_sided <= level {
            return Some(stop(Verdict::Better));
        }
        None
    }

    /// One line for the sweep's header.
    pub fn describe(&self) -> String {
        let levels: Vec<String> = (1..=self.looks.len())
            .map(|k| format!("{:.4}", self.level(k)))
            .collect();
        format!(
            "stop an arm as worse{} when the one-sided exact McNemar p ≤ the look's level ({} spending of α = {}: {})",
            if self.stop_better { " or better" } else { "" },
            self.rule.name(),
            self.alpha,
            levels.join(", ")
        )
    }
}

/// The standard normal CDF (erfc by the Numerical Recipes Chebyshev fit, |error| < 1.2e-7).
fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - erfc / 2.0
    } else {
        erfc / 2.0
    }
}

/// The standard normal quantile, by bisection on [`normal_cdf`].
fn normal_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (-10.0f64, 10.0f64);
    for _ in 0..100 {
        let mid = (lo + hi) / 2.0;
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo + hi) / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_spend_exactly_alpha() {
        for rule in [Rule::Bonferroni, Rule::Pocock, Rule::OBrienFleming] {
            let d = Design::batches(0.05, rule, 95, 10, false);
            assert_eq!(d.looks.len(), 10);
            assert_eq!(*d.looks.last().unwrap(), 95);
            let sum: f64 = (1..=10).map(|k| d.level(k)).sum();
            assert!((sum - 0.05).abs() < 1e-12, "{rule:?}: {sum}");
        }
        let obf = Design::batches(0.05, Rule::OBrienFleming, 100, 25, false);
        let pocock = Design::batches(0.05, Rule::Pocock, 100, 25, false);
        // O'Brien-Fleming spends almost nothing at the first quarter, Pocock much more.
        assert!(
            obf.level(1) < 1e-3 && pocock.level(1) > 0.015,
            "{} {}",
            obf.level(1),
            pocock.level(1)
        );
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 1e-6);
    }

    #[test]
    fn only_a_clear_difference_stops_an_arm() {
        let d = Design::batches(0.05, Rule::Pocock, 40, 10, false);
        assert_eq!(d.decide(1, 5, 0), None, "2^-5 > α_1");
        let s = d.decide(2, 10, 0).unwrap();
        assert_eq!((s.verdict, s.look), (Verdict::Worse, 2));
        assert!((s.p_value - 2f64.powi(-10)).abs() < 1e-15);
        assert_eq!(
            d.decide(2, 0, 10),
            None,
            "better stops only with stop_better"
        );
        let both = Design {
            stop_better: true,
            ..d
        };
        assert_eq!(both.decide(2, 0, 10).unwrap().verdict, Verdict::Better);
        assert_eq!(both.decide(4, 6, 5), None);
    }
}
