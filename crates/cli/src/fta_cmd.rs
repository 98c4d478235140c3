//! `cargo xtask fta FILE... [--top GATE] [--mcs] [--importance] [--mission-time T] [--json]`:
//! analyse a fault tree (Open-PSA MEF XML, or ftarm's JSON form; docs/fta.md).
//!
//! Prints the exact top-event probability (BDD), the number of minimal cut sets (counted on
//! the ZBDD, not enumerated) with the rare-event approximation, and on request the cut sets
//! themselves (or the prime implicants), the importance factors, Q(t) over the mission, the
//! MTTF and a seeded Monte Carlo. Several files make one model (definitions may be split).
//! Bad input is one line naming the element and exit 2 (main prints the error).

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_fta::{Analysis, Budget, FtaError, Importance, Literal, Options, Products};
use serde_json::json;
use std::path::PathBuf;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Analyse a fault tree: exact P(top), cut sets, importance, time, uncertainty.
    Fta(Args),
}

/// Arguments of `fta`.
#[derive(clap::Args)]
pub struct Args {
    /// The model: one or more MEF `.xml` files (definitions may be split across them) or
    /// one `.json` file in ftarm's form.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// The top gate (default: the one gate no other gate uses).
    #[arg(long, value_name = "GATE")]
    top: Option<String>,
    /// List the minimal cut sets (up to --max-sets), with the MCUB approximation.
    #[arg(long)]
    mcs: bool,
    /// List prime implicants instead of minimal cut sets (for non-coherent trees).
    #[arg(long)]
    prime_implicants: bool,
    /// Importance factors of every basic event.
    #[arg(long)]
    importance: bool,
    /// Mission time T at which probabilities are evaluated [same unit as the rates];
    /// also prints Q(t) at 10 steps up to T and, when every event is exponential, the MTTF.
    #[arg(long, value_name = "T")]
    mission_time: Option<f64>,
    /// Seeded Monte Carlo on the event probabilities, N trials.
    #[arg(long, value_name = "N")]
    monte_carlo: Option<usize>,
    /// Seed of the Monte Carlo generator.
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Most cut sets listed with --mcs.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    max_sets: usize,
    /// BDD node budget (refused beyond it, before allocating).
    #[arg(long, value_name = "N")]
    max_bdd_nodes: Option<usize>,
    /// One JSON object on one line.
    #[arg(long)]
    json: bool,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    let Cmd::Fta(args) = cmd;
    analyse(&args)
}

fn load(args: &Args) -> Result<Analysis> {
    let mut budget = Budget::default();
    if let Some(n) = args.max_bdd_nodes {
        budget.max_bdd_nodes = n;
    }
    let name = args.files[0].display().to_string();
    let loaded = if args.files.len() == 1 {
        ftarm_fta::load_path(&args.files[0], &budget)
    } else {
        let refs: Vec<&std::path::Path> = args.files.iter().map(PathBuf::as_path).collect();
        ftarm_fta::load_mef_files(&refs, &budget)
    };
    // Errors about a file already name it; the others get the (first) file as context.
    let tree = loaded.map_err(|e| match e {
        FtaError::Io { .. }
        | FtaError::Xml { .. }
        | FtaError::Json { .. }
        | FtaError::Element { .. } => anyhow::Error::new(e),
        e => anyhow::Error::new(e).context(name.clone()),
    })?;
    let mission_time = match args.mission_time {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            bail!("--mission-time: {t} is not a finite time ≥ 0")
        }
        Some(t) => t,
        None => Options::default().mission_time,
    };
    let options = Options {
        top: args.top.clone(),
        mission_time,
        budget,
        ..Options::default()
    };
    Analysis::new(tree, options).with_context(|| name)
}

fn set_text(a: &Analysis, s: &[Literal]) -> String {
    let names: Vec<String> = s
        .iter()
        .map(|l| {
            let n = a.event_name(l.event);
            if l.negated {
                format!("¬{n}")
            } else {
                n.to_string()
            }
        })
        .collect();
    format!("{{{}}}", names.join(", "))
}

fn analyse(args: &Args) -> Result<()> {
    let mut a = load(args)?;
    let products: Products = if args.prime_implicants {
        a.prime_implicants()?
    } else {
        a.minimal_cut_sets()?
    };
    let listed = if args.mcs || args.prime_implicants {
        let n = products.count();
        if n > args.max_sets as u128 {
            cli_util::note(format!(
                "{n} products: listing none (more than --max-sets {})",
                args.max_sets
            ));
            None
        } else {
            Some(products.enumerate(args.max_sets)?)
        }
    } else {
        None
    };
    let mcub = match &listed {
        Some(_) => Some(a.mcub(&products)?),
        None => None,
    };
    let importance = args.importance.then(|| a.importance(Some(&products)));
    let curve = args.mission_time.map(|t| {
        let times: Vec<f64> = (0..=10).map(|i| t * i as f64 / 10.0).collect();
        a.unavailability(&times)
    });
    let mttf = args.mission_time.map(|_| a.mttf());
    let mc = match args.monte_carlo {
        Some(n) => Some(a.monte_carlo(n, args.seed)?),
        None => None,
    };
    let r = Report {
        a: &a,
        products: &products,
        listed,
        mcub,
        importance,
        curve,
        mttf,
        mc,
    };
    if args.json {
        cli_util::print_json(&r.json())
    } else {
        r.print();
        Ok(())
    }
}

struct Report<'a> {
    a: &'a Analysis,
    products: &'a Products,
    listed: Option<Vec<Vec<Literal>>>,
    mcub: Option<f64>,
    importance: Option<Vec<Importance>>,
    curve: Option<Vec<(f64, f64)>>,
    mttf: Option<Result<f64, ftarm_fta::FtaError>>,
    mc: Option<ftarm_fta::Uncertainty>,
}

impl Report<'_> {
    fn kind(&self) -> &'static str {
        if self.products.prime_implicants {
            "prime implicants"
        } else {
            "minimal cut sets"
        }
    }

    fn json(&self) -> serde_json::Value {
        let a = self.a;
        json!({
            "model": a.tree().name,
            "top": a.top_name(),
            "mission_time": a.mission_time(),
            "coherent": a.is_coherent(),
            "bdd_nodes": a.bdd_size(),
            "probability": a.probability(),
            "products": {
                "kind": self.kind(),
                "count": self.products.count().to_string(),
                "by_order": self.products.distribution().iter().map(|c| c.to_string()).collect::<Vec<_>>(),
                "rare_event": a.rare_event(self.products),
                "mcub": self.mcub,
                "sets": self.listed.as_ref().map(|l| l.iter().map(|s| set_text(a, s)).collect::<Vec<_>>()),
            },
            "importance": self.importance,
            "unavailability": self.curve.as_ref().map(|c| c.iter().map(|(t, q)| json!({"t": t, "q": q})).collect::<Vec<_>>()),
            "mttf": self.mttf.as_ref().map(|m| match m {
                Ok(v) => json!(v),
                Err(e) => json!({"undefined": e.to_string()}),
            }),
            "monte_carlo": self.mc,
        })
    }

    fn print(&self) {
        let a = self.a;
        outln!(
            "{}: top `{}`, {} basic events, BDD {} nodes, {}",
            a.tree().name,
            a.top_name(),
            a.events_in_order().len(),
            a.bdd_size(),
            if a.is_coherent() {
                "coherent"
            } else {
                "non-coherent"
            }
        );
        outln!(
            "P(top) = {:.6e} (exact, BDD; t = {})",
            a.probability(),
            a.mission_time()
        );
        let dist: Vec<String> = self
            .products
            .distribution()
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(k, c)| format!("{k}: {c}"))
            .collect();
        outln!(
            "{}: {} (by order {}); rare-event approximation {:.6e}",
            self.kind(),
            self.products.count(),
            dist.join(", "),
            a.rare_event(self.products)
        );
        if let Some(m) = self.mcub {
            outln!("min-cut upper bound {m:.6e}");
        }
        for s in self.listed.iter().flatten() {
            outln!("  {}", set_text(a, s));
        }
        self.print_rest();
    }

    fn print_rest(&self) {
        if let Some(imp) = &self.importance {
            outln!(
                "{:>16} {:>11} {:>6} {:>11} {:>11} {:>11} {:>11} {:>9} {:>9}",
                "event",
                "p",
                "occ",
                "Birnbaum",
                "critical",
                "FV",
                "P(x|top)",
                "RAW",
                "RRW"
            );
            for i in imp {
                outln!(
                    "{:>16} {:>11.4e} {:>6} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>9.4} {:>9.4}",
                    i.event,
                    i.probability,
                    i.occurrence.unwrap_or(0),
                    i.birnbaum,
                    i.criticality,
                    i.fussell_vesely.unwrap_or(f64::NAN),
                    i.diagnostic,
                    i.raw,
                    i.rrw
                );
            }
        }
        for (t, q) in self.curve.iter().flatten() {
            outln!("Q({t}) = {q:.6e}");
        }
        match &self.mttf {
            Some(Ok(m)) => outln!("MTTF = {m:.6e}"),
            Some(Err(e)) => outln!("MTTF: {e}"),
            None => {}
        }
        if let Some(mc) = &self.mc {
            let q: Vec<String> = mc
                .quantiles
                .iter()
                .map(|(p, v)| format!("q{p}: {v:.4e}"))
                .collect();
            outln!(
                "Monte Carlo ({} trials, seed {}): mean {:.6e}, σ {:.4e}, {}",
                mc.trials,
                mc.seed,
                mc.mean,
                mc.sigma,
                q.join(", ")
            );
        }
    }
}
