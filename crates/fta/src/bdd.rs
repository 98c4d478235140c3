//! A reduced ordered binary decision diagram (ROBDD, Bryant 1986) and a zero-suppressed one
//! (ZBDD, Minato 1993), each a node table with a unique table (hash-consing, so that equal
//! functions are equal indices) and a lossy computed-table cache of operation results.
//!
//! Written here rather than taken from `oxidd` or `biodivine-lib-bdd` because the engine
//! needs, in one place: a hard node budget checked before every allocation (the crate's
//! refusal of a tree too large for memory), direct access to the nodes for the linear-time
//! passes of probability, Birnbaum importance and Monte Carlo, and a ZBDD built from the BDD
//! node by node by Rauzy's minimal-solutions and prime-implicant recursions, which neither
//! crate offers on its BDDs. No complement edges: the simpler invariant (one index per
//! function) is kept at the price of an explicit NOT.
//!
//! Nodes are numbered in creation order, so a node's children always have smaller indices:
//! ascending index order is a bottom-up topological order, which the passes use instead of
//! recursion.

use crate::FtaError;
use rustc_hash::FxHashMap;

/// The constant false (BDD) or the empty family (ZBDD).
pub const ZERO: u32 = 0;
/// The constant true (BDD) or the family {∅} (ZBDD).
pub const ONE: u32 = 1;
/// The variable of the terminals: below every real variable.
const TERMINAL: u32 = u32::MAX;

/// A decision node: `var ? hi : lo`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Node {
    /// The variable (its level: smaller is nearer the root).
    pub var: u32,
    /// The child when the variable is 0 (BDD) or absent (ZBDD).
    pub lo: u32,
    /// The child when the variable is 1 (BDD) or present (ZBDD).
    pub hi: u32,
}

/// The unique table, one open-addressing table per variable (as CUDD keeps one subtable per
/// level). Each level's slots hold the node's children beside its index, so that a lookup
/// reads one cache line in the common case (a general hash map keeps its control bytes in a
/// second array, hence a second line), and a miss ends on the free slot where the new node
/// goes (one probe sequence per `mk`). Splitting by level keeps the lookups of one phase of
/// an operation (which works through a few neighbouring levels at a time) within a few small
/// tables instead of spread over one table of the whole diagram: on das9701 the unique
/// table's first probe was most of the build's time, a cache and TLB miss each.
/// Index 0, the terminal ZERO, never enters the table, so a zeroed slot is an empty one;
/// nodes are never removed one by one (a collection rebuilds the table), so no tombstones.
/// The load is kept at most 3/4: 16–32 bytes a node.
#[derive(Debug, Default)]
struct Unique {
    levels: Vec<Level>,
}

/// One variable's subtable of [`Unique`].
#[derive(Debug)]
struct Level {
    slots: Vec<Slot>,
    /// Occupied slots.
    len: usize,
    /// 64 − log₂(slots): a hash's top bits are its home slot.
    shift: u32,
}

/// One slot of a [`Level`]: a node's children and its index (`idx == 0`: empty).
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    lo: u32,
    hi: u32,
    idx: u32,
}

impl Level {
    /// An empty subtable of `cap` slots (a power of two, at least 16).
    fn with_capacity(cap: usize) -> Self {
        let cap = cap.next_power_of_two().max(16);
        Level {
            slots: vec![Slot::default(); cap],
            len: 0,
            shift: 64 - cap.trailing_zeros(),
        }
    }

    /// Multiplicative hashing of the two children with a final avalanche (SplitMix64's
    /// finaliser), whose top bits are used: the children are nearby indices, which a weak
    /// hash would cluster under linear probing.
    fn home(&self, lo: u32, hi: u32) -> usize {
        let h = ((lo as u64) | ((hi as u64) << 32)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let h = (h ^ (h >> 31)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (h >> self.shift) as usize
    }

    /// The index of the node (lo, hi), or the free slot where it would go.
    fn find(&self, lo: u32, hi: u32) -> Result<u32, usize> {
        let mask = self.slots.len() - 1;
        let mut s = self.home(lo, hi);
        loop {
            let e = self.slots[s];
            if e.idx == 0 {
                return Err(s);
            }
            if e.lo == lo && e.hi == hi {
                return Ok(e.idx);
            }
            s = (s + 1) & mask;
        }
    }

    /// Inserts a node known to be absent, without the growth check.
    fn insert_new(&mut self, e: Slot) {
        if let Err(free) = self.find(e.lo, e.hi) {
            self.slots[free] = e;
            self.len += 1;
        }
    }

    /// Stores `e` in the free slot `free` that [`Level::find`] returned, doubling the
    /// subtable when it passes 3/4 full.
    fn put(&mut self, free: usize, e: Slot) {
        self.slots[free] = e;
        self.len += 1;
        if 4 * self.len > 3 * self.slots.len() {
            let old = std::mem::take(&mut self.slots);
            *self = Level::with_capacity(2 * old.len());
            for e in old.into_iter().filter(|e| e.idx != 0) {
                self.insert_new(e);
            }
        }
    }
}

impl Unique {
    /// The subtable of variable `var`, made on first use.
    fn level(&mut self, var: u32) -> &mut Level {
        let v = var as usize;
        if v >= self.levels.len() {
            self.levels.resize_with(v + 1, || Level::with_capacity(16));
        }
        &mut self.levels[v]
    }

    /// The index of node `n`, or the free slot of its level where it would go.
    fn find(&mut self, n: Node) -> Result<u32, usize> {
        self.level(n.var).find(n.lo, n.hi)
    }

    /// Stores node `n` as index `idx` in the free slot `free` that [`Unique::find`] returned.
    fn put(&mut self, free: usize, n: Node, idx: u32) {
        let (lo, hi) = (n.lo, n.hi);
        self.level(n.var).put(free, Slot { lo, hi, idx });
    }

    /// Empties the table and enters `nodes[2..]` (after a collection), each level sized for
    /// twice its nodes so that the build can go on before the next growth.
    fn rebuild(&mut self, nodes: &[Node]) {
        let mut count = vec![0usize; self.levels.len()];
        for nd in nodes.iter().skip(2) {
            let v = nd.var as usize;
            if v >= count.len() {
                count.resize(v + 1, 0);
            }
            count[v] += 1;
        }
        self.levels = count
            .iter()
            .map(|&c| Level::with_capacity(2 * c + 1))
            .collect();
        for (i, nd) in nodes.iter().enumerate().skip(2) {
            let (lo, hi, idx) = (nd.lo, nd.hi, i as u32);
            self.levels[nd.var as usize].insert_new(Slot { lo, hi, idx });
        }
    }
}

/// Node table, unique table and operation cache shared by both kinds of diagram.
#[derive(Debug)]
pub struct Table {
    nodes: Vec<Node>,
    unique: Unique,
    cache: Vec<(u32, u32, u32, u32)>,
    limit: usize,
    what: &'static str,
    /// The most nodes held at once (before a garbage collection).
    peak: usize,
}

impl Table {
    fn new(limit: usize, what: &'static str) -> Self {
        let t = Node {
            var: TERMINAL,
            lo: 0,
            hi: 0,
        };
        Table {
            nodes: vec![t, Node { lo: 1, hi: 1, ..t }],
            unique: Unique::default(),
            cache: vec![(u32::MAX, 0, 0, 0); 1 << 12],
            limit: limit.max(2),
            what,
            peak: 2,
        }
    }

    /// The node at index `i`.
    pub fn node(&self, i: u32) -> Node {
        self.nodes[i as usize]
    }

    /// The number of nodes allocated (terminals included).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Never true: the two terminals are always there.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The most nodes the table has held at once (garbage included).
    pub fn peak(&self) -> usize {
        self.peak.max(self.nodes.len())
    }

    /// The most nodes the table may hold (its budget).
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// The variable of node `i` (`u32::MAX` for a terminal).
    pub fn var(&self, i: u32) -> u32 {
        self.nodes[i as usize].var
    }

    fn intern(&mut self, n: Node) -> Result<u32, FtaError> {
        // One probe sequence finds the node or the free slot where it goes.
        let free = match self.unique.find(n) {
            Ok(i) => return Ok(i),
            Err(free) => free,
        };
        if self.nodes.len() >= self.limit {
            return Err(FtaError::Budget {
                what: self.what,
                limit: self.limit as u64,
            });
        }
        let i = self.nodes.len() as u32;
        self.nodes.push(n);
        self.unique.put(free, n, i);
        if self.nodes.len() > self.cache.len() && self.cache.len() < 1 << 24 {
            // Keep the cache about as large as the table (CUDD's policy, simplified).
            self.cache = vec![(u32::MAX, 0, 0, 0); self.cache.len() * 2];
        }
        Ok(i)
    }

    fn slot(&self, op: u32, a: u32, b: u32) -> usize {
        let h = (op as u64)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add((a as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F))
            .wrapping_add((b as u64).wrapping_mul(0x1656_67B1_9E37_79F9));
        ((h ^ (h >> 29)) as usize) & (self.cache.len() - 1)
    }

    fn cached(&self, op: u32, a: u32, b: u32) -> Option<u32> {
        let e = self.cache[self.slot(op, a, b)];
        (e.0 == op && e.1 == a && e.2 == b).then_some(e.3)
    }

    fn store(&mut self, op: u32, a: u32, b: u32, r: u32) {
        let s = self.slot(op, a, b);
        self.cache[s] = (op, a, b, r);
    }

    /// Garbage collection: keeps only the nodes reachable from `roots` (mark, then compact),
    /// renumbered in the same relative order, so that children still come before parents,
    /// and rewrites `roots` in place. The unique table is rebuilt and the operation cache
    /// emptied (its entries name the old indices). The functions, hence every result computed
    /// on them, are unchanged.
    pub fn collect(&mut self, roots: &mut [u32]) {
        let n = self.nodes.len();
        self.peak = self.peak.max(n);
        let mut live = vec![false; n];
        live[ZERO as usize] = true;
        live[ONE as usize] = true;
        for &r in roots.iter() {
            live[r as usize] = true;
        }
        // Children have smaller indices: one downward sweep marks everything reachable.
        for i in (2..n).rev() {
            if live[i] {
                let nd = self.nodes[i];
                live[nd.lo as usize] = true;
                live[nd.hi as usize] = true;
            }
        }
        let mut map = vec![u32::MAX; n];
        let mut w = 0usize;
        for (i, _) in live.iter().enumerate().filter(|(_, l)| **l) {
            let nd = self.nodes[i];
            self.nodes[w] = if i as u32 <= ONE {
                nd
            } else {
                Node {
                    var: nd.var,
                    lo: map[nd.lo as usize],
                    hi: map[nd.hi as usize],
                }
            };
            map[i] = w as u32;
            w += 1;
        }
        self.nodes.truncate(w);
        self.nodes.shrink_to(2 * w);
        self.unique.rebuild(&self.nodes);
        self.cache.fill((u32::MAX, 0, 0, 0));
        for r in roots.iter_mut() {
            *r = map[*r as usize];
        }
    }

    /// Nodes reachable from `root`, in ascending index order (children before parents).
    pub fn reachable(&self, root: u32) -> Vec<u32> {
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![root];
        let mut out = Vec::new();
        while let Some(i) = stack.pop() {
            if i <= ONE || !seen.insert(i) {
                continue;
            }
            out.push(i);
            let n = self.nodes[i as usize];
            stack.push(n.lo);
            stack.push(n.hi);
        }
        out.sort_unstable();
        out
    }
}

const AND: u32 = 0;
const OR: u32 = 1;
const XOR: u32 = 2;

/// A reduced ordered BDD over variables 0, 1, … (0 at the root).
#[derive(Debug)]
pub struct Bdd {
    /// The node table.
    pub t: Table,
}

impl Bdd {
    /// An empty manager that refuses to hold more than `limit` nodes.
    pub fn new(limit: usize) -> Self {
        Bdd {
            t: Table::new(limit, "BDD nodes"),
        }
    }

    /// The reduced node `var ? hi : lo`.
    pub fn mk(&mut self, var: u32, lo: u32, hi: u32) -> Result<u32, FtaError> {
        if lo == hi {
            return Ok(lo);
        }
        self.t.intern(Node { var, lo, hi })
    }

    /// The function of one variable.
    pub fn var(&mut self, v: u32) -> Result<u32, FtaError> {
        self.mk(v, ZERO, ONE)
    }

    /// f ∧ g.
    pub fn and(&mut self, f: u32, g: u32) -> Result<u32, FtaError> {
        self.apply(AND, f, g)
    }

    /// f ∨ g.
    pub fn or(&mut self, f: u32, g: u32) -> Result<u32, FtaError> {
        self.apply(OR, f, g)
    }

    /// f ⊕ g.
    pub fn xor(&mut self, f: u32, g: u32) -> Result<u32, FtaError> {
        self.apply(XOR, f, g)
    }

    /// ¬f.
    pub fn not(&mut self, f: u32) -> Result<u32, FtaError> {
        self.apply(XOR, f, ONE)
    }

    fn apply(&mut self, op: u32, f: u32, g: u32) -> Result<u32, FtaError> {
        let (f, g) = if f <= g { (f, g) } else { (g, f) };
        match op {
            AND if f == ZERO => return Ok(ZERO),
            AND if f == ONE || f == g => return Ok(g),
            OR if f == ZERO || f == g => return Ok(g),
            OR if f == ONE => return Ok(ONE),
            XOR if f == g => return Ok(ZERO),
            XOR if f == ZERO => return Ok(g),
            XOR if f == ONE && g == ONE => return Ok(ZERO),
            _ => {}
        }
        if let Some(r) = self.t.cached(op, f, g) {
            return Ok(r);
        }
        let (nf, ng) = (self.t.node(f), self.t.node(g));
        let v = nf.var.min(ng.var);
        let (f0, f1) = if nf.var == v { (nf.lo, nf.hi) } else { (f, f) };
        let (g0, g1) = if ng.var == v { (ng.lo, ng.hi) } else { (g, g) };
        let lo = self.apply(op, f0, g0)?;
        let hi = self.apply(op, f1, g1)?;
        let r = self.mk(v, lo, hi)?;
        self.t.store(op, f, g, r);
        Ok(r)
    }

    /// P(f = 1) when variable v is 1 with probability `p[v]`, independently (Shannon
    /// decomposition P(f) = p·P(f₁) + (1 − p)·P(f₀), one pass over the reachable nodes).
    pub fn probability(&self, root: u32, p: &[f64]) -> f64 {
        Compiled::new(self, root).probability(p)
    }
}

/// A BDD rooted at one node, copied into a compact array in bottom-up order: the form the
/// repeated passes (Monte Carlo, time curves, importance) run on.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// `(var, lo, hi)` with children as positions in this array; 0 and 1 are the terminals.
    pub nodes: Vec<Node>,
}

impl Compiled {
    /// Copies the nodes reachable from `root`; the root is the last element.
    pub fn new(bdd: &Bdd, root: u32) -> Self {
        let order = bdd.t.reachable(root);
        let mut pos = FxHashMap::default();
        pos.insert(ZERO, 0u32);
        pos.insert(ONE, 1u32);
        let mut nodes = vec![bdd.t.node(ZERO), bdd.t.node(ONE)];
        for &i in &order {
            let n = bdd.t.node(i);
            pos.insert(i, nodes.len() as u32);
            nodes.push(Node {
                var: n.var,
                lo: pos[&n.lo],
                hi: pos[&n.hi],
            });
        }
        if root <= ONE {
            // A constant: the "root" is the terminal itself, put last.
            nodes.push(bdd.t.node(root));
        }
        Compiled { nodes }
    }

    /// True when the function is a constant.
    pub fn constant(&self) -> Option<bool> {
        let r = self.nodes.last()?;
        (r.var == TERMINAL).then_some(r.lo == ONE)
    }

    /// P(f = 1) for independent variables with probabilities `p`.
    pub fn probability(&self, p: &[f64]) -> f64 {
        if let Some(c) = self.constant() {
            return if c { 1.0 } else { 0.0 };
        }
        let mut q = vec![0.0; self.nodes.len()];
        q[1] = 1.0;
        for (i, n) in self.nodes.iter().enumerate().skip(2) {
            let pv = p[n.var as usize];
            q[i] = pv * q[n.hi as usize] + (1.0 - pv) * q[n.lo as usize];
        }
        q[q.len() - 1]
    }

    /// ∂P(f)/∂p_v for every variable v (the Birnbaum importance), with P(f): a bottom-up pass
    /// for P of every node and a top-down pass for the probability π of reaching it, then
    /// ∂P/∂p_v = Σ_{nodes n on v} π(n)·(P(hi n) − P(lo n)).
    pub fn gradient(&self, p: &[f64]) -> (f64, Vec<f64>) {
        let mut grad = vec![0.0; p.len()];
        if let Some(c) = self.constant() {
            return (if c { 1.0 } else { 0.0 }, grad);
        }
        let m = self.nodes.len();
        let mut q = vec![0.0; m];
        q[1] = 1.0;
        for (i, n) in self.nodes.iter().enumerate().skip(2) {
            let pv = p[n.var as usize];
            q[i] = pv * q[n.hi as usize] + (1.0 - pv) * q[n.lo as usize];
        }
        let mut reach = vec![0.0; m];
        reach[m - 1] = 1.0;
        for i in (2..m).rev() {
            let n = self.nodes[i];
            let pv = p[n.var as usize];
            reach[n.hi as usize] += reach[i] * pv;
            reach[n.lo as usize] += reach[i] * (1.0 - pv);
            grad[n.var as usize] += reach[i] * (q[n.hi as usize] - q[n.lo as usize]);
        }
        (q[m - 1], grad)
    }

    /// The number of decision nodes (terminals excluded).
    pub fn size(&self) -> usize {
        if self.constant().is_some() {
            0
        } else {
            self.nodes.len() - 2
        }
    }
}

const UNION: u32 = 10;
const DIFF: u32 = 11;
const WITHOUT: u32 = 12;

/// A zero-suppressed BDD: a family of sets of variables, a node `v ? hi : lo` meaning
/// {S ∪ {v} : S ∈ hi} ∪ lo, with no node whose `hi` is the empty family.
#[derive(Debug)]
pub struct Zdd {
    /// The node table.
    pub t: Table,
}

impl Zdd {
    /// An empty manager that refuses to hold more than `limit` nodes.
    pub fn new(limit: usize) -> Self {
        Zdd {
            t: Table::new(limit, "ZBDD nodes"),
        }
    }

    /// The zero-suppressed node.
    pub fn mk(&mut self, var: u32, lo: u32, hi: u32) -> Result<u32, FtaError> {
        if hi == ZERO {
            return Ok(lo);
        }
        self.t.intern(Node { var, lo, hi })
    }

    /// P ∪ Q.
    pub fn union(&mut self, p: u32, q: u32) -> Result<u32, FtaError> {
        let (p, q) = if p <= q { (p, q) } else { (q, p) };
        if p == ZERO || p == q {
            return Ok(q);
        }
        if let Some(r) = self.t.cached(UNION, p, q) {
            return Ok(r);
        }
        let (np, nq) = (self.t.node(p), self.t.node(q));
        let r = if np.var < nq.var {
            let lo = self.union(np.lo, q)?;
            self.mk(np.var, lo, np.hi)?
        } else if nq.var < np.var {
            let lo = self.union(p, nq.lo)?;
            self.mk(nq.var, lo, nq.hi)?
        } else {
            let lo = self.union(np.lo, nq.lo)?;
            let hi = self.union(np.hi, nq.hi)?;
            self.mk(np.var, lo, hi)?
        };
        self.t.store(UNION, p, q, r);
        Ok(r)
    }

    /// P ∖ Q (set difference of families).
    pub fn diff(&mut self, p: u32, q: u32) -> Result<u32, FtaError> {
        if p == ZERO || p == q {
            return Ok(ZERO);
        }
        if q == ZERO {
            return Ok(p);
        }
        if let Some(r) = self.t.cached(DIFF, p, q) {
            return Ok(r);
        }
        let (np, nq) = (self.t.node(p), self.t.node(q));
        let r = if np.var < nq.var {
            let lo = self.diff(np.lo, q)?;
            self.mk(np.var, lo, np.hi)?
        } else if nq.var < np.var {
            self.diff(p, nq.lo)?
        } else {
            let lo = self.diff(np.lo, nq.lo)?;
            let hi = self.diff(np.hi, nq.hi)?;
            self.mk(np.var, lo, hi)?
        };
        self.t.store(DIFF, p, q, r);
        Ok(r)
    }

    /// The sets of P that contain no set of Q (Rauzy 1993, the `without` operator of the
    /// minimal-solutions algorithm).
    pub fn without(&mut self, p: u32, q: u32) -> Result<u32, FtaError> {
        if p == ZERO || q == ONE || p == q {
            return Ok(ZERO);
        }
        if q == ZERO {
            return Ok(p);
        }
        if p == ONE {
            // {∅} keeps ∅ unless Q holds ∅.
            return Ok(if self.has_empty(q) { ZERO } else { ONE });
        }
        if let Some(r) = self.t.cached(WITHOUT, p, q) {
            return Ok(r);
        }
        let (np, nq) = (self.t.node(p), self.t.node(q));
        let r = if np.var < nq.var {
            let lo = self.without(np.lo, q)?;
            let hi = self.without(np.hi, q)?;
            self.mk(np.var, lo, hi)?
        } else if nq.var < np.var {
            self.without(p, nq.lo)?
        } else {
            let lo = self.without(np.lo, nq.lo)?;
            let hi0 = self.without(np.hi, nq.hi)?;
            let hi = self.without(hi0, nq.lo)?;
            self.mk(np.var, lo, hi)?
        };
        self.t.store(WITHOUT, p, q, r);
        Ok(r)
    }

    fn has_empty(&self, mut q: u32) -> bool {
        while q > ONE {
            q = self.t.node(q).lo;
        }
        q == ONE
    }

    /// The number of sets in the family, without enumerating them (one bottom-up pass:
    /// |v ? hi : lo| = |hi| + |lo|). Saturates at `u128::MAX`.
    pub fn count(&self, root: u32) -> u128 {
        if root <= ONE {
            return root as u128;
        }
        let order = self.t.reachable(root);
        let mut c: FxHashMap<u32, u128> = FxHashMap::default();
        c.insert(ZERO, 0);
        c.insert(ONE, 1);
        for i in order {
            let n = self.t.node(i);
            let v = c[&n.lo].saturating_add(c[&n.hi]);
            c.insert(i, v);
        }
        c[&root]
    }
}
