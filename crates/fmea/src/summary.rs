//! Per-subsystem summaries and the severity × occurrence criticality matrix.

use crate::action_priority::ActionPriority;
use crate::rank::RankedRow;
use crate::scale::Scale;
use serde::Serialize;

/// Counts of Action Priorities (1–10 scales).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ApCounts {
    /// Rows with AP = H.
    pub high: usize,
    /// Rows with AP = M.
    pub medium: usize,
    /// Rows with AP = L.
    pub low: usize,
}

/// Figures for one subsystem path, including every row of the subsystems below it
/// (`arm` sums `arm/mechanical`, `arm/actuators` and `arm/sensors`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubsystemSummary {
    /// The path (`"arm/actuators"`).
    pub path: String,
    /// Number of `/`-separated segments minus one (`"arm"` 0, `"arm/actuators"` 1).
    pub depth: usize,
    /// Rows in the subsystem and below.
    pub rows: usize,
    /// Of which critical.
    pub critical: usize,
    /// Of which assumed (not in the paper).
    pub assumed: usize,
    /// Of which linked to a fault model.
    pub linked: usize,
    /// Largest RPN.
    pub max_rpn: u32,
    /// Sum of RPNs.
    pub total_rpn: u32,
    /// Mean RPN.
    pub mean_rpn: f64,
    /// Id of the best-ranked (most critical) row.
    pub top_id: String,
    /// Action Priority counts, on 1–10 scales only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub action_priority: Option<ApCounts>,
}

/// How many failure modes fall in each (severity, occurrence) cell — the classic FMECA
/// criticality matrix — with their ids, most critical first.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalityMatrix {
    scale: Scale,
    /// `cells[s - 1][o - 1]`: ids of the rows rated severity s and occurrence o.
    cells: Vec<Vec<Vec<String>>>,
}

impl CriticalityMatrix {
    /// An empty matrix for `scale`.
    pub fn new(scale: Scale) -> Self {
        let n = scale.max() as usize;
        Self {
            scale,
            cells: vec![vec![Vec::new(); n]; n],
        }
    }

    /// The scale of the axes.
    pub fn scale(&self) -> Scale {
        self.scale
    }

    /// Ids of the rows rated `severity` and `occurrence` (indices on the scale), most
    /// critical first. Empty for an index off the scale.
    pub fn ids(&self, severity: u8, occurrence: u8) -> &[String] {
        let n = self.scale.max();
        if (1..=n).contains(&severity) && (1..=n).contains(&occurrence) {
            &self.cells[severity as usize - 1][occurrence as usize - 1]
        } else {
            &[]
        }
    }

    /// Number of rows rated `severity` and `occurrence`.
    pub fn count(&self, severity: u8, occurrence: u8) -> usize {
        self.ids(severity, occurrence).len()
    }

    /// Total number of rows counted.
    pub fn total(&self) -> usize {
        self.cells.iter().flatten().map(Vec::len).sum()
    }

    fn add(&mut self, severity: u8, occurrence: u8, id: &str) {
        self.cells[severity as usize - 1][occurrence as usize - 1].push(id.to_string());
    }
}

/// JSON form: `counts[s-1][o-1]` and the non-empty cells with their ids.
impl Serialize for CriticalityMatrix {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Cell<'a> {
            severity: u8,
            occurrence: u8,
            ids: &'a [String],
        }
        #[derive(Serialize)]
        struct Out<'a> {
            scale: Scale,
            /// counts[s - 1][o - 1]
            counts: Vec<Vec<usize>>,
            cells: Vec<Cell<'a>>,
        }
        let n = self.scale.max();
        let counts = self
            .cells
            .iter()
            .map(|r| r.iter().map(Vec::len).collect())
            .collect();
        let mut cells = Vec::new();
        for s in (1..=n).rev() {
            for o in 1..=n {
                let ids = self.ids(s, o);
                if !ids.is_empty() {
                    cells.push(Cell {
                        severity: s,
                        occurrence: o,
                        ids,
                    });
                }
            }
        }
        Out {
            scale: self.scale,
            counts,
            cells,
        }
        .serialize(serializer)
    }
}

/// Builds the summaries (parents before children, in order of first appearance) and the
/// matrix from the ranked rows.
pub(crate) fn summarize(
    scale: Scale,
    ranked: &[RankedRow],
) -> (Vec<SubsystemSummary>, CriticalityMatrix) {
    // Paths in order of first appearance in the file, each preceded by its parents.
    let mut by_position: Vec<&RankedRow> = ranked.iter().collect();
    by_position.sort_by_key(|r| r.position);
    let mut paths: Vec<String> = Vec::new();
    for r in &by_position {
        let segments: Vec<&str> = r.row.subsystem.split('/').map(str::trim).collect();
        for k in 1..=segments.len() {
            let p = segments[..k].join("/");
            if !paths.contains(&p) {
                paths.push(p);
            }
        }
    }
    let within = |path: &str, r: &RankedRow| {
        let own: Vec<&str> = r.row.subsystem.split('/').map(str::trim).collect();
        let want: Vec<&str> = path.split('/').collect();
        own.len() >= want.len() && own[..want.len()] == want[..]
    };
    // A parent sorts before its children while keeping first-appearance order among
    // siblings: order by the first appearance of each path prefix, segment by segment.
    let rank_of = |p: &String| {
        let segs: Vec<&str> = p.split('/').collect();
        (1..=segs.len())
            .map(|k| {
                let prefix = segs[..k].join("/");
                paths
                    .iter()
                    .position(|q| *q == prefix)
                    .unwrap_or(usize::MAX)
            })
            .collect::<Vec<_>>()
    };
    let mut ordered = paths.clone();
    ordered.sort_by_key(|p| rank_of(p));

    let summaries = ordered
        .into_iter()
        .map(|path| {
            // `ranked` is in ranking order, so the first member is the top row.
            let members: Vec<&RankedRow> = ranked.iter().filter(|r| within(&path, r)).collect();
            let total_rpn: u32 = members.iter().map(|r| r.rpn).sum();
            let action_priority = ap_counts(scale, &members);
            SubsystemSummary {
                depth: path.matches('/').count(),
                rows: members.len(),
                critical: members.iter().filter(|r| r.critical).count(),
                assumed: members.iter().filter(|r| r.row.assumed).count(),
                linked: members.iter().filter(|r| r.row.fault.is_some()).count(),
                max_rpn: members.iter().map(|r| r.rpn).max().unwrap_or(0),
                total_rpn,
                mean_rpn: total_rpn as f64 / members.len().max(1) as f64,
                top_id: members
                    .first()
                    .map(|r| r.row.id.clone())
                    .unwrap_or_default(),
                action_priority,
                path,
            }
        })
        .collect();

    let mut matrix = CriticalityMatrix::new(scale);
    for r in ranked {
        matrix.add(r.row.severity, r.row.occurrence, &r.row.id);
    }
    (summaries, matrix)
}

/// The members' action priorities counted (1–10 scale only: the AIAG & VDA table is for it).
fn ap_counts(scale: Scale, members: &[&RankedRow]) -> Option<ApCounts> {
    match scale {
        Scale::OneToTen => {
            let mut c = ApCounts::default();
            for r in members {
                match r.action_priority {
                    Some(ActionPriority::High) => c.high += 1,
                    Some(ActionPriority::Medium) => c.medium += 1,
                    Some(ActionPriority::Low) => c.low += 1,
                    None => {}
                }
            }
            Some(c)
        }
        Scale::OneToFour => None,
    }
}
