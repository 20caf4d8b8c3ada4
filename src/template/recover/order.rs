//! Comparing texts up to Python set order: the organizers' generators iterate
//! hash-seeded sets, so two generations of one prompt list the same lines and
//! the same `[...]` / `{...}` items in other orders.

/// `line` with the items of each innermost `[...]` or `{...}` sorted.
pub fn set_order_key(line: &str) -> String {
    let mut out = String::new();
    let mut open: Option<usize> = None;
    let mut last = 0;
    for (i, c) in line.char_indices() {
        match c {
            '[' | '{' => open = Some(i),
            ']' | '}' => {
                if let Some(o) = open.take() {
                    out.push_str(&line[last..=o]);
                    let mut items: Vec<&str> = line[o + 1..i].split(", ").collect();
                    items.sort_unstable();
                    out.push_str(&items.join(", "));
                    last = i;
                }
            }
            _ => {}
        }
    }
    out.push_str(&line[last..]);
    out
}

/// The lines of `text` that are not blank, each as [`set_order_key`], sorted.
pub fn up_to_set_order(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(set_order_key)
        .collect();
    lines.sort_unstable();
    lines
}

/// Whether `a` and `b` differ at most in set order (and blank lines).
pub fn same_up_to_set_order(a: &str, b: &str) -> bool {
    a.len() == b.len() && up_to_set_order(a) == up_to_set_order(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_lines_in_any_order() {
        assert_eq!(
            set_order_key("x: ['B', 'A'] {'d', 'c'}"),
            "x: ['A', 'B'] {'c', 'd'}"
        );
        assert!(same_up_to_set_order(
            "a ['x', 'y']\nb\n",
            "b\na ['y', 'x']\n"
        ));
        assert!(!same_up_to_set_order("a ['x', 'y']\n", "a ['x', 'z']\n"));
    }
}
