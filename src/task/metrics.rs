//! Precision / recall / F1 exactly as the official code computes them (two
//! variants: VirtualHome's float zeros and BEHAVIOR's and TM's int zeros).

use crate::py::PyNum;

/// `eval_utils.precision_recall_f1` (VirtualHome GI): 0.0 on empty denominators.
pub fn prf_float(tp: i64, fp: i64, fn_: i64) -> (f64, f64, f64) {
    let p = if tp + fp != 0 {
        tp as f64 / (tp + fp) as f64
    } else {
        0.0
    };
    let r = if tp + fn_ != 0 {
        tp as f64 / (tp + fn_) as f64
    } else {
        0.0
    };
    let f = if p + r != 0.0 {
        2.0 * p * r / (p + r)
    } else {
        0.0
    };
    (p, r, f)
}

/// `compute_confusion_metrics` / `calculate_precision_recall_f1`: int 0 on
/// empty denominators (`> 0` and `!= 0` agree for the non-negative counts
/// BEHAVIOR and TM produce).
pub fn prf_int_zero(tp: i64, fp: i64, fn_: i64) -> (PyNum, PyNum, PyNum) {
    let p = PyNum::ratio_or_int_zero(tp as f64, (tp + fp) as f64);
    let r = PyNum::ratio_or_int_zero(tp as f64, (tp + fn_) as f64);
    let sum = p.value() + r.value();
    let f = if sum != 0.0 {
        PyNum::Float(2.0 * p.value() * r.value() / sum)
    } else {
        PyNum::Int(0)
    };
    (p, r, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeros_keep_their_python_type() {
        assert_eq!(prf_float(0, 0, 0), (0.0, 0.0, 0.0));
        assert_eq!(
            prf_int_zero(0, 0, 3),
            (PyNum::Int(0), PyNum::Float(0.0), PyNum::Int(0))
        );
        let (p, r, f) = prf_float(3, 1, 1);
        assert_eq!((p, r), (0.75, 0.75));
        assert!((f - 0.75).abs() < 1e-15);
    }
}
