//! The iteration order of `list(set(strings))` in CPython 3.11 with
//! `PYTHONHASHSEED=0`, which the official action-sequencing scorer uses for
//! the order of action goals (the corpus runs all used that seed).
//!
//! With the seed fixed to 0 CPython hashes `str` with SipHash-1-3 under an
//! all-zero key; a set is an open-addressing table (8 slots at first, linear
//! probes of 9 when they fit, then perturbed probing) iterated in slot order.

const LINEAR_PROBES: usize = 9;
const PERTURB_SHIFT: u32 = 5;

fn sipround(v: &mut [u64; 4]) {
    v[0] = v[0].wrapping_add(v[1]);
    v[1] = v[1].rotate_left(13);
    v[1] ^= v[0];
    v[0] = v[0].rotate_left(32);
    v[2] = v[2].wrapping_add(v[3]);
    v[3] = v[3].rotate_left(16);
    v[3] ^= v[2];
    v[0] = v[0].wrapping_add(v[3]);
    v[3] = v[3].rotate_left(21);
    v[3] ^= v[0];
    v[2] = v[2].wrapping_add(v[1]);
    v[1] = v[1].rotate_left(17);
    v[1] ^= v[2];
    v[2] = v[2].rotate_left(32);
}

/// SipHash-1-3 with key (0, 0).
fn siphash13_zero_key(data: &[u8]) -> u64 {
    let (k0, k1) = (0u64, 0u64);
    let mut v = [
        k0 ^ 0x736f6d6570736575,
        k1 ^ 0x646f72616e646f6d,
        k0 ^ 0x6c7967656e657261,
        k1 ^ 0x7465646279746573,
    ];
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        let m = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        v[3] ^= m;
        sipround(&mut v);
        v[0] ^= m;
    }
    let mut last = (data.len() as u64 & 0xff) << 56;
    for (i, &b) in chunks.remainder().iter().enumerate() {
        last |= (b as u64) << (8 * i);
    }
    v[3] ^= last;
    sipround(&mut v);
    v[0] ^= last;
    v[2] ^= 0xff;
    for _ in 0..3 {
        sipround(&mut v);
    }
    v[0] ^ v[1] ^ v[2] ^ v[3]
}

/// `hash(s)` under `PYTHONHASHSEED=0`, for strings CPython stores one byte
/// per character (Latin-1); `None` for others, whose hash input differs.
pub fn python_str_hash(s: &str) -> Option<i64> {
    let bytes: Vec<u8> = s
        .chars()
        .map(|c| u8::try_from(u32::from(c)).ok())
        .collect::<Option<_>>()?;
    if bytes.is_empty() {
        return Some(0);
    }
    let h = siphash13_zero_key(&bytes) as i64;
    Some(if h == -1 { -2 } else { h })
}

struct Table {
    slots: Vec<Option<(i64, usize)>>,
    fill: usize,
}

impl Table {
    fn insert_clean(slots: &mut [Option<(i64, usize)>], hash: i64, item: usize) {
        let mask = slots.len() - 1;
        let mut perturb = hash as u64;
        let mut i = (hash as u64 as usize) & mask;
        loop {
            if slots[i].is_none() {
                slots[i] = Some((hash, item));
                return;
            }
            if i + LINEAR_PROBES <= mask {
                for j in 1..=LINEAR_PROBES {
                    if slots[i + j].is_none() {
                        slots[i + j] = Some((hash, item));
                        return;
                    }
                }
            }
            perturb >>= PERTURB_SHIFT;
            i = (i
                .wrapping_mul(5)
                .wrapping_add(1)
                .wrapping_add(perturb as usize))
                & mask;
        }
    }

    /// `set_add_entry`; `eq` compares two items.
    fn add(&mut self, hash: i64, item: usize, eq: &dyn Fn(usize, usize) -> bool) {
        let mask = self.slots.len() - 1;
        let mut perturb = hash as u64;
        let mut i = (hash as u64 as usize) & mask;
        loop {
            let probes = if i + LINEAR_PROBES <= mask {
                LINEAR_PROBES
            } else {
                0
            };
            for j in 0..=probes {
                match self.slots[i + j] {
                    None => {
                        self.slots[i + j] = Some((hash, item));
                        self.fill += 1;
                        if self.fill * 5 >= mask * 3 {
                            self.resize(self.fill * 4);
                        }
                        return;
                    }
                    Some((h, other)) if h == hash && eq(other, item) => return,
                    Some(_) => {}
                }
            }
            perturb >>= PERTURB_SHIFT;
            i = (i
                .wrapping_mul(5)
                .wrapping_add(1)
                .wrapping_add(perturb as usize))
                & mask;
        }
    }

    fn resize(&mut self, min_used: usize) {
        let mut size = 8;
        while size <= min_used {
            size <<= 1;
        }
        let mut slots = vec![None; size];
        for (h, item) in self.slots.iter().flatten() {
            Table::insert_clean(&mut slots, *h, *item);
        }
        self.slots = slots;
    }
}

/// `list(set(items))` under `PYTHONHASHSEED=0`. `None` when an item is not
/// a one-byte-per-character string (its CPython hash is not reproduced).
pub fn python_set_order(items: &[String]) -> Option<Vec<String>> {
    let mut table = Table {
        slots: vec![None; 8],
        fill: 0,
    };
    let eq = |a: usize, b: usize| items[a] == items[b];
    for (i, s) in items.iter().enumerate() {
        table.add(python_str_hash(s)?, i, &eq);
    }
    Some(
        table
            .slots
            .iter()
            .flatten()
            .map(|&(_, i)| items[i].clone())
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(items: &[&str]) -> Vec<String> {
        items.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn hashes_match_cpython_with_seed_zero() {
        // PYTHONHASHSEED=0 python3.11 -c 'print(hash("TOUCH"))'
        assert_eq!(python_str_hash("TOUCH"), Some(-3140183309564480101));
        assert_eq!(python_str_hash("LOOKAT|WATCH"), Some(-2875486268017421137));
        assert_eq!(python_str_hash("a"), Some(4644417185603328019));
        assert_eq!(
            python_str_hash("WASH|RINSE|SCRUB|WIPE"),
            Some(-7214763402072087745)
        );
        assert_eq!(python_str_hash(""), Some(0));
    }

    #[test]
    fn set_order_matches_cpython() {
        // TOUCH lands in slot 3, LOOKAT|WATCH in slot 7, whatever the insertion order.
        let want = v(&["TOUCH", "LOOKAT|WATCH"]);
        assert_eq!(
            python_set_order(&v(&["LOOKAT|WATCH", "TOUCH"])),
            Some(want.clone())
        );
        assert_eq!(
            python_set_order(&v(&["TOUCH", "LOOKAT|WATCH", "TOUCH"])),
            Some(want)
        );
        assert_eq!(python_set_order(&v(&["\u{4e00}"])), None);
    }
}
