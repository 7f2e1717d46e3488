//! `continuum bn check` and `continuum bn query`.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{anyhow, Context as _};
use clap::{Args, Subcommand};
use knowledge::{BayesNet, Evidence, VarId};

use super::{Failure, InputError as _, RuntimeError as _};

#[derive(Debug, Subcommand)]
pub enum BnCommand {
    /// Validate a BIF file and summarise the network.
    Check {
        /// The network, a BIF file.
        file: PathBuf,
    },
    /// Print posterior marginals given evidence.
    Query(QueryArgs),
}

#[derive(Debug, Args)]
pub struct QueryArgs {
    /// The network, a BIF file.
    file: PathBuf,
    /// Hard evidence `VARIABLE=STATE`; repeat for several variables (one state per variable:
    /// the same observation twice is taken once, two different states are refused).
    #[arg(long = "evidence", short = 'e', value_name = "X=x")]
    evidence: Vec<String>,
    /// Soft (likelihood) evidence `VARIABLE=p0,p1,...`, one value per state; repeatable.
    #[arg(long = "soft", value_name = "X=p0,p1,...")]
    soft: Vec<String>,
    /// Variables to report (default: all, in declaration order); repeatable.
    #[arg(long = "target", short = 't', value_name = "X")]
    target: Vec<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(cmd: BnCommand) -> Result<(), Failure> {
    match cmd {
        BnCommand::Check { file } => check(&file),
        BnCommand::Query(args) => query(&args),
    }
}

/// Reads a network; says once if rows that summed to one only within tolerance were rescaled.
fn load(file: &std::path::Path) -> Result<BayesNet, Failure> {
    let net = BayesNet::from_bif_file(file).input()?;
    let rescaled = net.renormalised();
    if !rescaled.is_empty() {
        const NAMED: usize = 8;
        let rows: usize = rescaled.iter().map(|(_, r)| r).sum();
        let mut names: Vec<String> = rescaled
            .iter()
            .take(NAMED)
            .map(|(v, r)| format!("`{}` ({r})", net.variable(*v).name))
            .collect();
        if rescaled.len() > NAMED {
            names.push(format!("and {} more", rescaled.len() - NAMED));
        }
        tracing::warn!(
            "{}: renormalised {rows} CPT row(s) that summed to 1 only within {:e} in {} variable(s): {}",
            file.display(),
            knowledge::ROW_SUM_TOLERANCE,
            rescaled.len(),
            names.join(", ")
        );
    }
    Ok(net)
}

fn split_assignment(text: &str) -> Result<(&str, &str), Failure> {
    text.split_once('=')
        .map(|(a, b)| (a.trim(), b.trim()))
        .filter(|(a, b)| !a.is_empty() && !b.is_empty())
        .ok_or_else(|| anyhow!("`{text}` is not of the form VARIABLE=VALUE"))
        .input()
}

fn check(file: &std::path::Path) -> Result<(), Failure> {
    let net = load(file)?;
    let n = net.len();
    let edges = net.edge_count();
    let roots: Vec<&str> = net
        .ids()
        .filter(|&v| net.parents(v).is_empty())
        .map(|v| net.variable(v).name.as_str())
        .collect();
    let leaves: Vec<&str> = net
        .ids()
        .filter(|&v| net.children(v).is_empty())
        .map(|v| net.variable(v).name.as_str())
        .collect();
    let parameters: usize = net.ids().map(|v| net.cpt(v).table.len()).sum();
    let max_parents = net.ids().map(|v| net.parents(v).len()).max().unwrap_or(0);
    let components = undirected_components(&net);
    // A DAG is a polytree exactly when its skeleton is a forest.
    let shape = if edges + components == n {
        "polytree (no undirected loops)"
    } else {
        "has undirected loops"
    };
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}: ok", file.display()).runtime()?;
    writeln!(out, "network      {}", net.name()).runtime()?;
    writeln!(out, "variables    {n}").runtime()?;
    writeln!(
        out,
        "edges        {edges} (at most {max_parents} parents per node)"
    )
    .runtime()?;
    writeln!(out, "parameters   {parameters}").runtime()?;
    writeln!(
        out,
        "structure    {shape}, {components} connected component(s)"
    )
    .runtime()?;
    writeln!(out, "roots        {}", roots.join(", ")).runtime()?;
    writeln!(out, "leaves       {}", leaves.join(", ")).runtime()?;
    for v in net.ids() {
        let var = net.variable(v);
        let parents: Vec<&str> = net
            .parents(v)
            .iter()
            .map(|p| net.variable(*p).name.as_str())
            .collect();
        let given = if parents.is_empty() {
            String::new()
        } else {
            format!(" | {}", parents.join(", "))
        };
        writeln!(out, "  {}{given}  {{{}}}", var.name, var.states.join(", ")).runtime()?;
    }
    Ok(())
}

fn undirected_components(net: &BayesNet) -> usize {
    let n = net.len();
    let mut seen = vec![false; n];
    let mut components = 0;
    for start in net.ids() {
        if seen[start.index()] {
            continue;
        }
        components += 1;
        let mut stack = vec![start];
        seen[start.index()] = true;
        while let Some(v) = stack.pop() {
            for &u in net.parents(v).iter().chain(net.children(v)) {
                if !seen[u.index()] {
                    seen[u.index()] = true;
                    stack.push(u);
                }
            }
        }
    }
    components
}

/// The evidence of `--evidence` and `--soft`: each variable observed or given a likelihood once
/// (the same observation twice counts once).
fn query_evidence(args: &QueryArgs, net: &BayesNet, source: &str) -> Result<Evidence, Failure> {
    let mut evidence = Evidence::new();
    // Each variable's evidence as given: (variable, `Some(state)` for an observation, `None`
    // for a likelihood).
    let mut given: Vec<(String, Option<String>)> = Vec::new();
    for e in &args.evidence {
        let (var, state) = split_assignment(e)?;
        match given.iter().find(|(v, _)| v == var) {
            // The same observation again: it tells nothing new.
            Some((_, Some(s))) if s == state => continue,
            Some((_, Some(s))) => {
                return Err(anyhow!(
                    "--evidence {e}: `{var}` is already observed as `{s}`; one variable cannot be in two states"
                ))
                .input();
            }
            Some((_, None)) | None => {}
        }
        given.push((var.to_string(), Some(state.to_string())));
        evidence
            .observe(net, var, state)
            .with_context(|| format!("--evidence {e} for {source}"))
            .input()?;
    }
    for s in &args.soft {
        let (var, values) = split_assignment(s)?;
        if given.iter().any(|(v, _)| v == var) {
            return Err(anyhow!(
                "--soft {s}: evidence on `{var}` is given more than once (give each variable one observation or one likelihood)"
            ))
            .input();
        }
        given.push((var.to_string(), None));
        let values: Vec<f64> = values
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .map_err(|_| anyhow!("--soft {s}: `{}` is not a number", v.trim()))
            })
            .collect::<Result<_, _>>()
            .input()?;
        evidence
            .likelihood(net, var, &values)
            .with_context(|| format!("--soft {s} for {source}"))
            .input()?;
    }
    Ok(evidence)
}

fn query(args: &QueryArgs) -> Result<(), Failure> {
    let net = load(&args.file)?;
    let source = args.file.display().to_string();
    let evidence = query_evidence(args, &net, &source)?;
    let targets: Vec<VarId> = if args.target.is_empty() {
        net.ids().collect()
    } else {
        args.target
            .iter()
            .map(|t| {
                net.var(t)
                    .ok_or_else(|| anyhow!("--target {t}: unknown variable `{t}` in {source}"))
            })
            .collect::<Result<_, _>>()
            .input()?
    };
    let posteriors = net
        .posteriors(&targets, &evidence)
        .with_context(|| format!("querying {source}"))
        .input()?;

    let mut out = std::io::stdout().lock();
    if args.json {
        let mut map = serde_json::Map::new();
        for (t, p) in targets.iter().zip(&posteriors) {
            let var = net.variable(*t);
            let states: serde_json::Map<String, serde_json::Value> = var
                .states
                .iter()
                .zip(p)
                .map(|(s, v)| (s.clone(), serde_json::json!(v)))
                .collect();
            map.insert(var.name.clone(), serde_json::Value::Object(states));
        }
        let doc = serde_json::json!({
            "network": net.name(),
            "file": source,
            "evidence": args.evidence,
            "soft": args.soft,
            "posteriors": map,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc).runtime()?).runtime()?;
        return Ok(());
    }
    writeln!(
        out,
        "network {} ({source}), {} variables",
        net.name(),
        net.len()
    )
    .runtime()?;
    if !evidence.is_empty() {
        let given: Vec<&str> = args
            .evidence
            .iter()
            .chain(&args.soft)
            .map(String::as_str)
            .collect();
        writeln!(out, "given {}", given.join("; ")).runtime()?;
    }
    let width = targets
        .iter()
        .map(|t| net.variable(*t).name.len())
        .max()
        .unwrap_or(1);
    for (t, p) in targets.iter().zip(&posteriors) {
        let var = net.variable(*t);
        let cells: Vec<String> = var
            .states
            .iter()
            .zip(p)
            .map(|(s, v)| format!("{s} {v:.4}"))
            .collect();
        writeln!(out, "{:width$}  {}", var.name, cells.join("  ")).runtime()?;
    }
    Ok(())
}
