//! CPython 3.11's hashing and set layout under `PYTHONHASHSEED=0`, so the
//! order in which the official code iterates a `set` can be reproduced.
//!
//! Strings hash with SipHash-1-3 over their latin-1 / UCS-2 / UCS-4 storage
//! with an all-zero key (seed 0 disables randomisation), small ints hash to
//! themselves, tuples with the xxHash-style combiner of `tuplehash`. [`PySet`]
//! follows `Objects/setobject.c`: open addressing, 9 linear probes, then
//! perturbed probing, resize at 3/5 fill; iteration is table order.

/// A Python value as far as hashing goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PyKey {
    Str(String),
    Int(i64),
    Tuple(Vec<PyKey>),
}

impl PyKey {
    pub fn hash(&self) -> i64 {
        match self {
            PyKey::Str(s) => str_hash(s),
            PyKey::Int(i) => int_hash(*i),
            PyKey::Tuple(items) => tuple_hash(items.iter().map(PyKey::hash)),
        }
    }
}

fn rotl(x: u64, b: u32) -> u64 {
    x.rotate_left(b)
}

/// SipHash-1-3 as in CPython's `Python/pyhash.c`.
fn siphash13(k0: u64, k1: u64, data: &[u8]) -> u64 {
    let mut v0 = k0 ^ 0x736f_6d65_7073_6575;
    let mut v1 = k1 ^ 0x646f_7261_6e64_6f6d;
    let mut v2 = k0 ^ 0x6c79_6765_6e65_7261;
    let mut v3 = k1 ^ 0x7465_6462_7974_6573;
    let round = |v0: &mut u64, v1: &mut u64, v2: &mut u64, v3: &mut u64| {
        *v0 = v0.wrapping_add(*v1);
        *v2 = v2.wrapping_add(*v3);
        *v1 = rotl(*v1, 13) ^ *v0;
        *v3 = rotl(*v3, 16) ^ *v2;
        *v0 = rotl(*v0, 32);
        *v2 = v2.wrapping_add(*v1);
        *v0 = v0.wrapping_add(*v3);
        *v1 = rotl(*v1, 17) ^ *v2;
        *v3 = rotl(*v3, 21) ^ *v0;
        *v2 = rotl(*v2, 32);
    };
    let mut chunks = data.chunks_exact(8);
    for c in &mut chunks {
        let mi = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        v3 ^= mi;
        round(&mut v0, &mut v1, &mut v2, &mut v3);
        v0 ^= mi;
    }
    let mut t = 0u64;
    for (i, b) in chunks.remainder().iter().enumerate() {
        t |= (*b as u64) << (8 * i);
    }
    let b = ((data.len() as u64) << 56) | t;
    v3 ^= b;
    round(&mut v0, &mut v1, &mut v2, &mut v3);
    v0 ^= b;
    v2 ^= 0xff;
    for _ in 0..3 {
        round(&mut v0, &mut v1, &mut v2, &mut v3);
    }
    (v0 ^ v1) ^ (v2 ^ v3)
}

/// `hash(str)` under `PYTHONHASHSEED=0`.
pub fn str_hash(s: &str) -> i64 {
    if s.is_empty() {
        return 0;
    }
    let max = s.chars().map(|c| c as u32).max().unwrap_or(0);
    let bytes: Vec<u8> = if max < 0x100 {
        s.chars().map(|c| c as u8).collect()
    } else if max < 0x10000 {
        s.chars().flat_map(|c| (c as u16).to_le_bytes()).collect()
    } else {
        s.chars().flat_map(|c| (c as u32).to_le_bytes()).collect()
    };
    fix_minus_one(siphash13(0, 0, &bytes) as i64)
}

/// `hash(int)`: the value modulo the Mersenne prime 2**61 - 1, sign kept.
pub fn int_hash(i: i64) -> i64 {
    const MODULUS: i128 = (1 << 61) - 1;
    let m = (i as i128).abs() % MODULUS;
    let h = if i < 0 { -m } else { m } as i64;
    fix_minus_one(h)
}

fn fix_minus_one(h: i64) -> i64 {
    if h == -1 { -2 } else { h }
}

/// `hash(tuple)` of items with the given hashes (CPython >= 3.8).
pub fn tuple_hash(items: impl ExactSizeIterator<Item = i64>) -> i64 {
    const P1: u64 = 11_400_714_785_074_694_791;
    const P2: u64 = 14_029_467_366_897_019_727;
    const P5: u64 = 2_870_177_450_012_600_261;
    let len = items.len() as u64;
    let mut acc = P5;
    for lane in items {
        acc = acc.wrapping_add((lane as u64).wrapping_mul(P2));
        acc = acc.rotate_left(31);
        acc = acc.wrapping_mul(P1);
    }
    acc = acc.wrapping_add(len ^ (P5 ^ 3_527_539));
    if acc == u64::MAX {
        return 1_546_275_796;
    }
    acc as i64
}

const MIN_SIZE: usize = 8;
const LINEAR_PROBES: usize = 9;
const PERTURB_SHIFT: u32 = 5;

#[derive(Debug, Clone)]
enum Slot<T> {
    Empty,
    Dummy,
    Active(i64, T),
}

/// A CPython `set` of keys `T` with precomputed hashes; equality is `T: Eq`.
#[derive(Debug, Clone)]
pub struct PySet<T> {
    table: Vec<Slot<T>>,
    fill: usize,
    used: usize,
}

impl<T: Clone + Eq> Default for PySet<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Clone + Eq> PySet<T> {
    pub fn new() -> Self {
        PySet {
            table: vec![Slot::Empty; MIN_SIZE],
            fill: 0,
            used: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.used
    }

    pub fn is_empty(&self) -> bool {
        self.used == 0
    }

    fn mask(&self) -> usize {
        self.table.len() - 1
    }

    /// `set.add`: `set_add_entry`.
    pub fn add(&mut self, hash: i64, key: T) {
        let mask = self.mask();
        let mut freeslot: Option<usize> = None;
        for j in probe(hash, mask) {
            match &self.table[j] {
                Slot::Empty => {
                    if let Some(f) = freeslot {
                        self.used += 1;
                        self.table[f] = Slot::Active(hash, key);
                        return;
                    }
                    self.fill += 1;
                    self.used += 1;
                    self.table[j] = Slot::Active(hash, key);
                    if self.fill * 5 >= mask * 3 {
                        let n = if self.used > 50_000 {
                            self.used * 2
                        } else {
                            self.used * 4
                        };
                        self.resize(n);
                    }
                    return;
                }
                Slot::Active(h, k) if *h == hash && *k == key => return,
                Slot::Dummy => {
                    if freeslot.is_none() {
                        freeslot = Some(j);
                    }
                }
                Slot::Active(..) => {}
            }
        }
        unreachable!("a set table always has an empty slot")
    }

    /// `set.discard`.
    pub fn discard(&mut self, hash: i64, key: &T) {
        if let Some(j) = self.lookup(hash, key) {
            self.table[j] = Slot::Dummy;
            self.used -= 1;
        }
    }

    pub fn contains(&self, hash: i64, key: &T) -> bool {
        self.lookup(hash, key).is_some()
    }

    fn lookup(&self, hash: i64, key: &T) -> Option<usize> {
        for j in probe(hash, self.mask()) {
            match &self.table[j] {
                Slot::Empty => return None,
                Slot::Active(h, k) if *h == hash && k == key => return Some(j),
                _ => {}
            }
        }
        unreachable!("a set table always has an empty slot")
    }

    fn resize(&mut self, minused: usize) {
        let mut newsize = MIN_SIZE;
        while newsize <= minused {
            newsize <<= 1;
        }
        let old = std::mem::replace(&mut self.table, vec![Slot::Empty; newsize]);
        self.fill = self.used;
        for slot in old {
            if let Slot::Active(h, k) = slot {
                insert_clean(&mut self.table, h, k);
            }
        }
    }

    /// Entries in iteration order.
    pub fn iter(&self) -> impl Iterator<Item = (i64, &T)> {
        self.table.iter().filter_map(|s| match s {
            Slot::Active(h, k) => Some((*h, k)),
            _ => None,
        })
    }

    /// `set_merge`: what `set(other)`, `s.update(other_set)` and `a | b` do.
    pub fn merge(&mut self, other: &PySet<T>) {
        if other.used == 0 {
            return;
        }
        if (self.fill + other.used) * 5 >= self.mask() * 3 {
            self.resize((self.used + other.used) * 2);
        }
        if self.fill == 0 && self.mask() == other.mask() && other.fill == other.used {
            self.table = other.table.clone();
            self.fill = other.fill;
            self.used = other.used;
            return;
        }
        if self.fill == 0 {
            self.fill = other.used;
            self.used = other.used;
            for (h, k) in other.iter() {
                insert_clean(&mut self.table, h, k.clone());
            }
            return;
        }
        for (h, k) in other.iter() {
            self.add(h, k.clone());
        }
    }

    /// `a | b` (`set_union`): a copy of `a` updated with `b`.
    pub fn union(&self, other: &PySet<T>) -> PySet<T> {
        let mut result = PySet::new();
        result.merge(self);
        result.merge(other);
        result
    }

    /// `a - b` (`set_difference`).
    pub fn difference(&self, other: &PySet<T>) -> PySet<T> {
        if (self.used >> 2) > other.used {
            let mut result = PySet::new();
            result.merge(self);
            for (h, k) in other.iter() {
                result.discard(h, k);
            }
            return result;
        }
        let mut result = PySet::new();
        for (h, k) in self.iter() {
            if !other.contains(h, k) {
                result.add(h, k.clone());
            }
        }
        result
    }
}

fn insert_clean<T>(table: &mut [Slot<T>], hash: i64, key: T) {
    let mask = table.len() - 1;
    for j in probe(hash, mask) {
        if matches!(table[j], Slot::Empty) {
            table[j] = Slot::Active(hash, key);
            return;
        }
    }
}

/// The slots `setobject.c` visits for `hash` in a table of `mask + 1`, in
/// order: each start and, where they fit before the end of the table, its
/// `LINEAR_PROBES` neighbours; then the next perturbed start. Endless: a
/// table always has an empty slot, which ends every caller's walk.
fn probe(hash: i64, mask: usize) -> Probe {
    let start = (hash as u64 as usize) & mask;
    Probe {
        start,
        next: start,
        last: Probe::last(start, mask),
        mask,
        perturb: hash as u64,
    }
}

struct Probe {
    start: usize,
    next: usize,
    last: usize,
    mask: usize,
    perturb: u64,
}

impl Probe {
    fn last(start: usize, mask: usize) -> usize {
        if start + LINEAR_PROBES <= mask {
            start + LINEAR_PROBES
        } else {
            start
        }
    }
}

impl Iterator for Probe {
    type Item = usize;

    #[inline]
    fn next(&mut self) -> Option<usize> {
        if self.next > self.last {
            self.perturb >>= PERTURB_SHIFT;
            self.start = (self
                .start
                .wrapping_mul(5)
                .wrapping_add(1)
                .wrapping_add(self.perturb as usize))
                & self.mask;
            self.next = self.start;
            self.last = Probe::last(self.start, self.mask);
        }
        self.next += 1;
        Some(self.next - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Values printed by `PYTHONHASHSEED=0 python3.11 -c 'print(hash(...))'`.
    #[test]
    fn hashes_match_cpython_seed_zero() {
        assert_eq!(str_hash("abc"), -4_594_863_902_769_663_758);
        assert_eq!(str_hash(""), 0);
        assert_eq!(str_hash(&"a".repeat(20)), 3_291_541_819_775_287_794);
        let t = PyKey::Tuple(vec![PyKey::Int(1), PyKey::Str("x".into())]);
        assert_eq!(t.hash(), 2_860_330_065_215_977_949);
        let t = PyKey::Tuple(vec![PyKey::Str("tv".into()), PyKey::Int(410)]);
        assert_eq!(t.hash(), -5_315_372_319_891_147_137);
    }

    #[test]
    fn set_iteration_matches_cpython_seed_zero() {
        // s = set(); [s.add(('c%d' % i, i)) for i in range(30)]; list(s)[:8]
        let mut s = PySet::new();
        for i in 0..30i64 {
            let k = PyKey::Tuple(vec![PyKey::Str(format!("c{i}")), PyKey::Int(i)]);
            s.add(k.hash(), k);
        }
        let first: Vec<i64> = s
            .iter()
            .take(8)
            .map(|(_, k)| match k {
                PyKey::Tuple(v) => match v[1] {
                    PyKey::Int(i) => i,
                    _ => -1,
                },
                _ => -1,
            })
            .collect();
        assert_eq!(first, vec![8, 21, 4, 22, 20, 26, 2, 9]);
    }
}
