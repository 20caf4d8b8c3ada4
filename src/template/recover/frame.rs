//! A prompt version's frame: the fixed text around the organizers' variables,
//! learned from a corpus of prompts whose values are known, and the parser
//! that reads any prompt of that version back into its values.
//!
//! Learning locates each known value in its prompt (verbatim, or as the same
//! lines and list items in another order: the organizers' generators iterate
//! hash-seeded sets), takes the text between values as that prompt's fixed
//! parts, and keeps the fixed parts most prompts agree on. Each variable also
//! gets a shape from the values found (the prefix and suffix all share,
//! whether any spans lines), which the parser uses to choose among the places
//! where the next fixed text occurs.

use super::order::{same_up_to_set_order, set_order_key};
use crate::template::dialect::Segment;
use std::collections::HashMap;

/// What every value of a variable had in the corpus.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Shape {
    prefix: String,
    suffix: String,
    multiline: bool,
}

impl Shape {
    /// The prefix and suffix all `values` share, as whole lines without digits
    /// (a line with an id or a count is instance data, whatever the corpus shows).
    fn learn(values: &[&str]) -> Shape {
        let mut prefix = values.first().copied().unwrap_or("").to_string();
        let mut suffix = prefix.clone();
        for v in values {
            while !v.starts_with(prefix.as_str()) {
                prefix.pop();
            }
            while !v.ends_with(suffix.as_str()) {
                suffix.remove(0);
            }
        }
        let prefix: String = prefix
            .split_inclusive('\n')
            .take_while(|l| l.ends_with('\n') && !l.contains(|c: char| c.is_ascii_digit()))
            .collect();
        let at_line_start = values
            .iter()
            .all(|v| v.len() == suffix.len() || v.as_bytes()[v.len() - suffix.len() - 1] == b'\n');
        let body = suffix.trim_end_matches('\n');
        let suffix = match body.find('\n') {
            _ if at_line_start => suffix.clone(),
            Some(i) => suffix[i + 1..].to_string(),
            None => suffix[body.len()..].to_string(),
        };
        let keep = suffix
            .split_inclusive('\n')
            .rev()
            .take_while(|l| !l.contains(|c: char| c.is_ascii_digit()))
            .map(str::len)
            .sum::<usize>();
        Shape {
            prefix,
            suffix: suffix[suffix.len() - keep..].to_string(),
            multiline: values
                .iter()
                .any(|v| v.trim_end_matches('\n').contains('\n')),
        }
    }

    /// Why `value` is not of this shape, or `None`.
    fn mismatch(&self, value: &str) -> Option<String> {
        if !value.starts_with(self.prefix.as_str()) {
            Some(format!("does not start with {:?}", clip(&self.prefix)))
        } else if !value.ends_with(self.suffix.as_str()) {
            Some(format!("does not end with {:?}", clip(&self.suffix)))
        } else if value.len() < self.prefix.len().max(self.suffix.len()) {
            Some("is shorter than its fixed start and end".into())
        } else if !self.multiline && value.trim_end_matches('\n').contains('\n') {
            Some("spans several lines where every known value is one line".into())
        } else {
            None
        }
    }
}

/// The first 60 characters of `s`.
pub(super) fn clip(s: &str) -> String {
    match s.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// A learned prompt version.
#[derive(Debug, Clone)]
pub struct Frame {
    /// What the version is called in errors and reports.
    pub version: String,
    /// `texts[i]` comes before `vars[i]`; the last one ends the prompt.
    texts: Vec<String>,
    vars: Vec<String>,
    shapes: Vec<Shape>,
    /// Prompts that agreed on these texts, of those whose values were located.
    pub agreed: usize,
    pub located: usize,
}

/// Why a frame could not be learned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LearnFailure(pub String);

/// Why a prompt does not parse: the part that failed and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseFailure {
    pub part: String,
    pub why: String,
    /// How many variables were read before it failed (to report the closest version).
    pub depth: usize,
}

/// One prompt of a learning corpus: its text and, where they are known, its
/// values: per variable the candidates (another data version may show
/// another), tried in order.
pub struct Sample<'a> {
    pub prompt: &'a str,
    pub values: Option<Vec<Vec<String>>>,
}

/// Where `value` starts in `prompt` at or after `from`: verbatim at a line
/// end, else the same text up to set order at a line start.
fn locate(prompt: &str, from: usize, value: &str) -> Option<usize> {
    if value.is_empty() {
        return None;
    }
    let rest = &prompt[from..];
    let at_line_end =
        |end: usize| value.ends_with('\n') || end == rest.len() || rest[end..].starts_with('\n');
    if let Some((i, _)) = rest
        .match_indices(value)
        .find(|(i, _)| at_line_end(i + value.len()))
    {
        return Some(from + i);
    }
    let first_lines: Vec<String> = value.lines().map(set_order_key).collect();
    let mut start = 0;
    while start < rest.len() {
        let window = rest.get(start..start + value.len());
        if let Some(w) = window {
            let first = w.lines().next().unwrap_or("");
            if first_lines.contains(&set_order_key(first)) && same_up_to_set_order(w, value) {
                return Some(from + start);
            }
        }
        match rest[start..].find('\n') {
            Some(n) => start += n + 1,
            None => break,
        }
    }
    None
}

impl Frame {
    /// Learns the frame of the variables in `layout` (their text order) from `samples`.
    pub fn learn(
        version: &str,
        layout: &[Segment],
        samples: &[Sample],
    ) -> Result<Frame, LearnFailure> {
        let vars: Vec<String> = layout
            .iter()
            .filter_map(Segment::var)
            .map(str::to_string)
            .collect();
        let mut votes: HashMap<Vec<String>, Vec<Vec<String>>> = HashMap::new();
        let mut lost: HashMap<&str, usize> = HashMap::new();
        let mut located = 0;
        for s in samples {
            let Some(values) = &s.values else { continue };
            let mut pos = 0;
            let mut texts = Vec::new();
            let mut found = Vec::new();
            let mut ok = true;
            for (name, candidates) in vars.iter().zip(values) {
                let at = candidates
                    .iter()
                    .find_map(|v| locate(s.prompt, pos, v).map(|start| (start, v)));
                match at {
                    Some((start, value)) => {
                        texts.push(s.prompt[pos..start].to_string());
                        found.push(s.prompt[start..start + value.len()].to_string());
                        pos = start + value.len();
                    }
                    None => {
                        *lost.entry(name.as_str()).or_default() += 1;
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                located += 1;
                texts.push(s.prompt[pos..].to_string());
                votes.entry(texts).or_default().push(found);
            }
        }
        let Some((texts, found)) = votes.into_iter().max_by_key(|(_, f)| f.len()) else {
            let worst = lost.iter().max_by_key(|(_, n)| **n);
            return Err(LearnFailure(match worst {
                Some((name, n)) => format!(
                    "no prompt with known values could be read: `{name}` was not found in {n} of them"
                ),
                None => "no prompt of the corpus has known values".into(),
            }));
        };
        if found.len() * 2 <= located {
            return Err(LearnFailure(format!(
                "no fixed text is shared by most prompts (the most shared: {} of {located})",
                found.len()
            )));
        }
        let shapes = (0..vars.len())
            .map(|i| Shape::learn(&found.iter().map(|f| f[i].as_str()).collect::<Vec<_>>()))
            .collect();
        Ok(Frame {
            version: version.to_string(),
            texts,
            vars,
            shapes,
            agreed: found.len(),
            located,
        })
    }

    /// The variables in text order (a name repeats where the text repeats it).
    pub fn variables(&self) -> &[String] {
        &self.vars
    }

    /// The values of `prompt`, in [`variables`](Self::variables) order.
    pub fn parse(&self, prompt: &str) -> Result<Vec<String>, ParseFailure> {
        let first = &self.texts[0];
        if !prompt.starts_with(first.as_str()) {
            return Err(ParseFailure {
                part: match self.vars.first() {
                    Some(v) => format!("the fixed text before `{v}`"),
                    None => "the prompt".into(),
                },
                why: format!("the prompt does not start with {:?}", clip(first)),
                depth: 0,
            });
        }
        let mut budget = 100_000usize;
        let ends = self.walk(prompt, 0, first.len(), &mut budget)?;
        let mut values = Vec::new();
        let mut pos = first.len();
        for (i, end) in ends.into_iter().enumerate() {
            values.push(prompt[pos..end].to_string());
            pos = end + self.texts[i + 1].len();
        }
        for (i, name) in self.vars.iter().enumerate() {
            if let Some(j) = self.vars[..i].iter().position(|n| n == name)
                && values[i] != values[j]
            {
                return Err(ParseFailure {
                    part: format!("`{name}`"),
                    why: "the prompt shows it twice with different values".into(),
                    depth: i,
                });
            }
        }
        Ok(values)
    }

    /// The ends of the values from variable `i` on, its value starting at `pos`.
    fn walk(
        &self,
        prompt: &str,
        i: usize,
        pos: usize,
        budget: &mut usize,
    ) -> Result<Vec<usize>, ParseFailure> {
        let Some(name) = self.vars.get(i) else {
            return Ok(Vec::new());
        };
        let fail = |why: String| ParseFailure {
            part: format!("`{name}`"),
            why,
            depth: i,
        };
        *budget = budget
            .checked_sub(1)
            .ok_or_else(|| fail("too many ways to read it".into()))?;
        let next = &self.texts[i + 1];
        let rest = &prompt[pos..];
        let candidates: Vec<usize> = if i + 1 == self.vars.len() {
            if !rest.ends_with(next.as_str()) {
                return Err(fail(format!(
                    "the prompt does not end with the fixed text after it, {:?}",
                    clip(next)
                )));
            }
            vec![rest.len() - next.len()]
        } else if next.is_empty() {
            (0..=rest.len())
                .filter(|&k| rest.is_char_boundary(k))
                .collect()
        } else {
            rest.match_indices(next.as_str()).map(|(k, _)| k).collect()
        };
        if candidates.is_empty() {
            return Err(fail(format!(
                "the fixed text after it, {:?}, is missing",
                clip(next)
            )));
        }
        let mut deepest: Option<ParseFailure> = None;
        for k in candidates {
            let value = &rest[..k];
            if let Some(why) = self.shapes[i].mismatch(value) {
                if deepest.as_ref().is_none_or(|d| d.depth <= i) {
                    deepest = Some(fail(format!("its value {why}")));
                }
                continue;
            }
            match self.walk(prompt, i + 1, pos + k + next.len(), budget) {
                Ok(mut ends) => {
                    ends.insert(0, pos + k);
                    return Ok(ends);
                }
                Err(e) => {
                    if deepest.as_ref().is_none_or(|d| d.depth <= e.depth) {
                        deepest = Some(e);
                    }
                    if *budget == 0 {
                        break;
                    }
                }
            }
        }
        Err(deepest.unwrap_or_else(|| fail("no reading fits".into())))
    }

    /// The prompt of this version with `values` (in [`variables`](Self::variables) order).
    pub fn render(&self, values: &[String]) -> String {
        let mut out = self.texts[0].clone();
        for (v, t) in values.iter().zip(&self.texts[1..]) {
            out.push_str(v);
            out.push_str(t);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Vec<Segment> {
        vec![
            Segment::Text("Objects:\n".into()),
            Segment::Var("objects".into()),
            Segment::Text("\n".into()),
            Segment::Var("goals".into()),
            Segment::Text("End.".into()),
        ]
    }

    fn sample<'a>(prompt: &'a str, values: &[&str]) -> Sample<'a> {
        Sample {
            prompt,
            values: Some(values.iter().map(|v| vec![v.to_string()]).collect()),
        }
    }

    #[test]
    fn learns_another_wording_and_reads_values_back() {
        let a = "Objects, as follows:\na ['X', 'Y']\n----\n\ng1\n----\nThe end.";
        let b = "Objects, as follows:\nb []\nc ['Z']\n----\n\n----\nThe end.";
        // The known values list `a`'s items in another order.
        let f = Frame::learn(
            "test",
            &layout(),
            &[
                sample(a, &["a ['Y', 'X']\n----\n", "g1\n----\n"]),
                sample(b, &["b []\nc ['Z']\n----\n", "----\n"]),
            ],
        )
        .unwrap();
        assert_eq!((f.agreed, f.located), (2, 2));
        let c = "Objects, as follows:\nd []\n----\n\ng2\n----\nThe end.";
        let values = f.parse(c).unwrap();
        assert_eq!(values, vec!["d []\n----\n", "g2\n----\n"]);
        assert_eq!(f.render(&values), c);
    }

    #[test]
    fn a_broken_prompt_names_the_part() {
        let a = "Objects:\nx\n----\n\ng\n----\nEnd.";
        let f = Frame::learn("t", &layout(), &[sample(a, &["x\n----\n", "g\n----\n"])]).unwrap();
        let e = f.parse("Garbage").unwrap_err();
        assert_eq!(e.part, "the fixed text before `objects`");
        let e = f.parse("Objects:\nx\n----\n\ng\n----\n").unwrap_err();
        assert_eq!(e.part, "`goals`");
        assert!(e.why.contains("does not end with"), "{}", e.why);
        let e = f.parse("Objects:\nx\n\ng\n----\nEnd.").unwrap_err();
        assert_eq!(e.part, "`objects`", "{e:?}");
    }

    #[test]
    fn nothing_known_cannot_be_learned() {
        let e = Frame::learn(
            "t",
            &layout(),
            &[Sample {
                prompt: "x",
                values: None,
            }],
        )
        .unwrap_err();
        assert!(e.0.contains("no prompt"), "{}", e.0);
    }
}
