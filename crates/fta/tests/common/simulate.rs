//! An independent estimate of P(top) for the tests: Monte Carlo simulation of the gate graph
//! itself (no BDD), 64 trials per machine word. Each basic event's failures over the trial
//! stream are drawn by geometric skipping (the gap to the next failure is
//! ⌊ln U / ln(1 − p)⌋, U uniform on (0, 1]), so the cost is one draw per failure, not per
//! trial; the gates are then evaluated bitwise, in post-order, on each block of words.

use ftarm_fta::build::post_order;
use ftarm_fta::{Arg, FaultTree, Formula, Op};
use rand::{RngExt, SeedableRng};

const BLOCK: usize = 256;

/// One event's failure stream: the index of its next failed trial.
struct Stream {
    p: f64,
    next: u64,
}

impl Stream {
    fn gap(&self, rng: &mut rand_chacha::ChaCha8Rng) -> u64 {
        if self.p <= 0.0 {
            return u64::MAX / 2;
        }
        if self.p >= 1.0 {
            return 0;
        }
        let u = 1.0 - rng.random::<f64>(); // (0, 1]
        ((u.ln() / (1.0 - self.p).ln()).floor() as u64).min(u64::MAX / 4)
    }

    /// Fills `words` (trials `start·64 ..`) with this event's failures.
    fn fill(&mut self, rng: &mut rand_chacha::ChaCha8Rng, start: u64, words: &mut [u64]) {
        words.fill(0);
        let end = start + 64 * words.len() as u64;
        while self.next < end {
            let i = self.next - start;
            words[(i / 64) as usize] |= 1 << (i % 64);
            self.next += 1 + self.gap(rng);
        }
    }
}

/// The gate formula `f` on the first `n` words of the block.
fn eval(f: &Formula, ev: &[Vec<u64>], gates: &[Vec<u64>], n: usize) -> Vec<u64> {
    let x: Vec<Vec<u64>> = f
        .args
        .iter()
        .map(|a| match a {
            Arg::Basic(e) => ev[*e][..n].to_vec(),
            Arg::Gate(g) => gates[*g][..n].to_vec(),
            Arg::Const(c) => vec![if *c { !0 } else { 0 }; n],
            Arg::Formula(s) => eval(s, ev, gates, n),
            Arg::House(_) => panic!("house events are not simulated"),
        })
        .collect();
    let fold = |unit: u64, op: fn(u64, u64) -> u64| {
        x.iter().fold(vec![unit; n], |mut acc, xi| {
            acc.iter_mut().zip(xi).for_each(|(a, b)| *a = op(*a, *b));
            acc
        })
    };
    let map = |v: Vec<u64>, op: fn(u64) -> u64| v.into_iter().map(op).collect::<Vec<u64>>();
    match f.op {
        Op::And => fold(!0, |a, b| a & b),
        Op::Or => fold(0, |a, b| a | b),
        Op::Xor => fold(0, |a, b| a ^ b),
        Op::Nand => map(fold(!0, |a, b| a & b), |a| !a),
        Op::Nor => map(fold(0, |a, b| a | b), |a| !a),
        Op::Not => map(x[0].clone(), |a| !a),
        Op::Null => x[0].clone(),
        Op::Imply => x[0].iter().zip(&x[1]).map(|(a, b)| !a | b).collect(),
        Op::Iff => x[0].iter().zip(&x[1]).map(|(a, b)| !(a ^ b)).collect(),
        Op::Atleast(k) => {
            let k = k as usize;
            let mut t = vec![vec![0u64; n]; k + 1];
            t[0] = vec![!0; n];
            for xi in &x {
                for j in (1..=k).rev() {
                    for w in 0..n {
                        t[j][w] |= xi[w] & t[j - 1][w];
                    }
                }
            }
            t.swap_remove(k)
        }
        Op::Cardinality(..) => panic!("cardinality is not simulated"),
    }
}

/// The number of the `64·words` simulated trials in which gate `top` is true, with every basic
/// event failing independently with its probability at the mission time `t`.
pub fn simulate(tree: &FaultTree, top: usize, t: f64, words: usize, seed: u64) -> u64 {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut streams: Vec<Stream> = tree
        .probabilities(t)
        .into_iter()
        .map(|p| Stream { p, next: 0 })
        .collect();
    for s in &mut streams {
        s.next = s.gap(&mut rng);
    }
    let post = post_order(tree, top);
    let mut ev = vec![vec![0u64; BLOCK]; streams.len()];
    let mut gates = vec![vec![0u64; BLOCK]; tree.gates.len()];
    let mut hits = 0u64;
    let mut start = 0usize;
    while start < words {
        let n = BLOCK.min(words - start);
        for (s, e) in streams.iter_mut().zip(ev.iter_mut()) {
            s.fill(&mut rng, 64 * start as u64, &mut e[..n]);
        }
        for &g in &post {
            let v = eval(&tree.gates[g].formula, &ev, &gates, n);
            gates[g][..n].copy_from_slice(&v);
        }
        hits += gates[top][..n]
            .iter()
            .map(|x| u64::from(x.count_ones()))
            .sum::<u64>();
        start += n;
    }
    hits
}
