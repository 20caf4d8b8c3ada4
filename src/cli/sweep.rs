//! `eaiw sweep`: an ablation run by the workbench. The grid (variants ×
//! settings) is priced and confirmed before anything is sent; then each
//! look asks every active arm for the next batch of the same instances
//! (each arm its own session, resumed by name), compares each arm with the
//! baseline and stops the clearly worse ones (`sweep::sequential`). The
//! state file is saved after every step, so the same command resumes a
//! killed sweep. `--summary` prints the table of a sweep without running.

use super::runner::{Display, Executed, SessionRun, choose, ending, provider_config, run_session};
use super::{Failure, SweepArgs};
use crate::data::EaiData;
use crate::llm::{Cache, CacheMode, OpenAiCompatible, ProviderConfig};
use crate::run::RunPlan;
use crate::session::{Session, Store};
use crate::sweep::estimate::{self, Calibration, Estimate};
use crate::sweep::grid::{Setting, Spec};
use crate::sweep::sequential::{Design, Rule};
use crate::sweep::state::{self, SweepState};
use crate::sweep::summary;
use crate::template::Library;
use crate::template::library::DEFAULT_DIR;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::io::{BufRead, Write};
use std::path::Path;
use std::sync::Arc;

pub fn run(args: &SweepArgs, out: &mut impl Write) -> Result<(), Failure> {
    let store = args.store.store();
    if args.summary {
        let name = match (&args.config, &args.name) {
            (Some(p), _) => Spec::read(p).map_err(Failure::input)?.name,
            (None, Some(n)) => n.clone(),
            (None, None) => {
                return Err(Failure::input(
                    "--summary needs --name NAME or --config FILE",
                ));
            }
        };
        let path = state::path(store.dir(), &name);
        let s = state::load(&path).map_err(Failure::input)?.ok_or_else(|| {
            Failure::input(format!("no sweep `{name}` in {}", store.dir().display()))
        })?;
        let excluded = store.flags(s.spec.pair())?.excluded();
        return report(&s, &store, &excluded, None, None, args.json, out);
    }
    let spec = spec(args)?;
    let path = state::path(store.dir(), &spec.name);
    let saved = state::load(&path).map_err(Failure::input)?;
    if let Some(s) = &saved
        && s.spec_sha256 != spec.sha256()
    {
        return Err(Failure::input(format!(
            "sweep `{}` exists ({}) with another spec; give the new one another name, or remove that file to start over",
            spec.name,
            path.display()
        )));
    }
    let pair = spec.pair();
    let excluded = store.flags(pair)?.excluded();
    let config = provider_config(&args.provider)?;
    let data = Arc::new(EaiData::fetch_and_open()?);
    let names = variant_names(&spec)?;
    let arms = spec.arms(&names).map_err(Failure::input)?;
    let all: Vec<String> = data.pair(pair)?.iter().map(|i| i.id.to_string()).collect();
    let order = spec.order(&all);
    if order.is_empty() {
        return Err(Failure::input("the sweep has no instance"));
    }
    let design = Design::batches(
        spec.alpha,
        spec.rule,
        order.len(),
        spec.batch,
        spec.stop_better,
    );
    let mut st = saved.unwrap_or_else(|| SweepState::new(spec.clone(), order, design, arms));
    let mode = args.cache.mode();
    let cache = match mode {
        CacheMode::Off => None,
        _ => Some(Cache::open_default().map_err(|e| Failure::other(e.to_string()))?),
    };
    // Every arm's plan over every instance: the estimate, then each look's part.
    let mut plans = Vec::new();
    let mut configs = Vec::new();
    for a in &st.arms {
        let choice = choose(&data, pair, &a.arm.variant)?;
        let c = arm_config(&config, &a.arm.setting);
        let plan = RunPlan::build(&data, pair, &a.arm.variant, &choice, &c, &st.order)?;
        plans.push(plan);
        configs.push(c);
    }
    let cache = cache.as_ref().filter(|_| mode == CacheMode::ReadWrite);
    let (est, tokens_of) = estimate_grid(&st, &store, &plans, &configs, &config, cache)?;
    let mut header = vec![format!(
        "sweep {} ({pair}, {}): {} arm(s) = {} variant(s) × {} setting(s), baseline {}; {} instances in {} look(s) of {}{}",
        spec.name,
        config.model,
        st.arms.len(),
        names.len(),
        spec.settings().len(),
        st.arms[0].arm.name,
        st.order.len(),
        st.design.looks.len(),
        spec.batch,
        if st.looks_done > 0 {
            format!("; resuming after look {}", st.looks_done)
        } else {
            String::new()
        }
    )];
    header.extend(est.lines());
    header.push(format!("rule: {}", st.design.describe()));
    for l in &header {
        if args.json {
            eprintln!("{l}");
        } else {
            writeln!(out, "{l}")?;
        }
    }
    if est.requests > est.cached && !args.yes && !confirmed()? {
        return Err(Failure::input(
            "not confirmed: nothing was sent (--yes answers yes)",
        ));
    }
    state::save(&path, &st).map_err(Failure::other)?;
    let ran = drive(
        &mut st, &path, &data, &store, &plans, &configs, mode, &excluded,
    )?;
    let calibration = calibration(&st, &store, &tokens_of, est.scale.map_or(1.0, |(f, _)| f))?;
    report(
        &st,
        &store,
        &excluded,
        Some(&est),
        Some(calibration),
        args.json,
        out,
    )?;
    match ran {
        Some(r) => ending(
            &[r],
            &format!("run the same command again to resume sweep {}", spec.name),
        ),
        None => Ok(()),
    }
}

/// The estimate of what is still to send (the arms' instances up to their
/// last look without a reply), looking each request up in `cache`; and
/// every planned prompt's estimated tokens by its hash, for the check.
fn estimate_grid(
    st: &SweepState,
    store: &Store,
    plans: &[RunPlan],
    configs: &[ProviderConfig],
    config: &ProviderConfig,
    cache: Option<&Cache>,
) -> Result<(Estimate, HashMap<String, u64>), Failure> {
    let rule = st.spec.tokenizer;
    let mut tokens_of: HashMap<String, u64> = HashMap::new();
    let mut items = Vec::new();
    for (k, a) in st.arms.iter().enumerate() {
        let provider =
            OpenAiCompatible::new(configs[k].clone()).map_err(|e| Failure::input(e.to_string()))?;
        let done = match store.exists(&a.arm.session) {
            true => store.load(&a.arm.session)?.done(),
            false => HashSet::new(),
        };
        let last = a.stopped.map_or(st.design.looks.len(), |s| s.look);
        let planned: HashSet<&String> = st.ids_at(last).iter().collect();
        for item in &plans[k].items {
            let e = estimate::item(rule, &provider, cache, &item.request);
            tokens_of.insert(item.prompt_sha256.clone(), e.prompt_tokens);
            if planned.contains(&item.identifier) && !done.contains(&item.identifier) {
                items.push(e);
            }
        }
    }
    let price = if config.mode == crate::llm::batch_api::Mode::Batch {
        config.batch_price()
    } else {
        config.price
    };
    let est = Estimate::of(&items, rule, st.spec.output_tokens, price);
    Ok((est, tokens_of))
}

/// Asks on stderr; true for `y` / `yes`.
fn confirmed() -> Result<bool, Failure> {
    eprint!("send? [y/N] ");
    let mut line = String::new();
    std::io::stdin().lock().read_line(&mut line)?;
    Ok(matches!(
        line.trim().to_ascii_lowercase().as_str(),
        "y" | "yes"
    ))
}

/// The spec of `--config`, or of the flags.
fn spec(args: &SweepArgs) -> Result<Spec, Failure> {
    if let Some(p) = &args.config {
        return Spec::read(p).map_err(Failure::input);
    }
    let (Some(name), Some(env), Some(task)) = (&args.name, args.pair.env, args.pair.task) else {
        return Err(Failure::input(
            "sweep needs --config FILE.toml, or --name, --env, --task and --template or --variants",
        ));
    };
    let settings = args
        .settings
        .iter()
        .enumerate()
        .map(|(i, s)| Setting::parse_flag(s, i))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::input)?;
    let rule = match args.rule.as_deref() {
        None => Rule::default(),
        Some(r) => serde_json::from_value(serde_json::Value::String(r.into())).map_err(|_| {
            Failure::input(format!(
                "--rule {r}: use bonferroni, pocock or obrien-fleming"
            ))
        })?,
    };
    let tokenizer = match &args.tokenizer {
        None => Default::default(),
        Some(t) => t.clone().try_into().map_err(Failure::input)?,
    };
    let spec = Spec {
        name: name.clone(),
        env,
        task,
        template: args.template.clone(),
        variants: args.variants.clone(),
        baseline: args.baseline.clone(),
        ids: args.ids.clone(),
        limit: args.limit,
        seed: args.seed,
        batch: args.batch,
        alpha: args.alpha,
        rule,
        stop_better: args.stop_better,
        tokenizer,
        output_tokens: args.output_tokens,
        settings,
    };
    spec.check().map_err(Failure::input)?;
    Ok(spec)
}

/// The family's variants (all of them), then the listed templates.
fn variant_names(spec: &Spec) -> Result<Vec<String>, Failure> {
    let mut names = Vec::new();
    if let Some(f) = &spec.template {
        let lib = Library::scan(Path::new(DEFAULT_DIR));
        let t = lib.find(spec.pair(), f).ok_or_else(|| {
            Failure::input(format!(
                "no template `{f}` for {} in {DEFAULT_DIR}/",
                spec.pair()
            ))
        })?;
        names.extend(t.variants().into_iter().map(|v| v.meta.name));
    }
    for v in &spec.variants {
        if !names.contains(v) {
            names.push(v.clone());
        }
    }
    Ok(names)
}

/// The provider with the setting's parameters laid over its own.
fn arm_config(config: &ProviderConfig, setting: &Setting) -> ProviderConfig {
    let mut c = config.clone();
    c.params = c.params.overlay(&setting.params());
    c
}

/// Runs the looks still to do; `Some` when a run ended short (a signal or
/// instances without a reply): the sweep stops there, saved.
#[allow(clippy::too_many_arguments)]
fn drive(
    st: &mut SweepState,
    path: &Path,
    data: &Arc<EaiData>,
    store: &Store,
    plans: &[RunPlan],
    configs: &[ProviderConfig],
    mode: CacheMode,
    excluded: &BTreeSet<String>,
) -> Result<Option<(Executed, Session)>, Failure> {
    while !st.finished() {
        let look = st.looks_done + 1;
        let ids: HashSet<String> = st.ids_at(look).iter().cloned().collect();
        for k in 0..st.arms.len() {
            let a = &st.arms[k];
            if a.stopped.is_some() || a.looks_done >= look {
                continue;
            }
            let mut plan = plans[k].clone();
            plan.items.retain(|i| ids.contains(&i.identifier));
            plan.render_failures.retain(|f| ids.contains(&f.identifier));
            let instances = plan.instance_ids();
            let name = a.arm.session.clone();
            let label = format!("{} look {look}", a.arm.name);
            let run = SessionRun {
                store,
                config: &configs[k],
                mode,
                name: &name,
                excluded: excluded.clone(),
                resume_finished: true,
                instances: Some(instances),
                display: Display::Bar,
                label: &label,
            };
            let ran = run_session(Arc::clone(data), plan, run, &mut std::io::stderr())?;
            let session = store.load(&name)?;
            // An instance the variant cannot render never gets a reply: it does not hold the look up.
            let unrenderable: HashSet<&String> = plans[k]
                .render_failures
                .iter()
                .map(|f| &f.identifier)
                .collect();
            let short = ran.signal.is_some()
                || super::runner::missing(&session)
                    .iter()
                    .any(|id| !unrenderable.contains(id));
            if short {
                state::save(path, st).map_err(Failure::other)?;
                return Ok(Some((ran, session)));
            }
            st.arms[k].looks_done = look;
            state::save(path, st).map_err(Failure::other)?;
        }
        let baseline = store.load(&st.arms[0].arm.session)?;
        for k in 1..st.arms.len() {
            if st.arms[k].stopped.is_some() {
                continue;
            }
            let arm = store.load(&st.arms[k].arm.session)?;
            let c = crate::session::compare::compare(&baseline, &arm, excluded)
                .map_err(|e| Failure::other(e.to_string()))?;
            let decision = st
                .design
                .decide(look, c.broken.len() as u64, c.fixed.len() as u64);
            if let Some(s) = decision {
                eprintln!(
                    "look {look}: {} stopped as {:?} (broken {}, fixed {}, one-sided p {:.2e} ≤ {:.4})",
                    st.arms[k].arm.name, s.verdict, s.broken, s.fixed, s.p_value, s.level
                );
            }
            st.arms[k].stopped = decision;
        }
        st.looks_done = if st.arms[1..].iter().all(|a| a.stopped.is_some()) {
            st.design.looks.len()
        } else {
            look
        };
        state::save(path, st).map_err(Failure::other)?;
    }
    Ok(None)
}

/// The estimate (the rule's count × `scale`) against the provider's counts over the live replies.
fn calibration(
    st: &SweepState,
    store: &Store,
    tokens_of: &HashMap<String, u64>,
    scale: f64,
) -> Result<Calibration, Failure> {
    let mut pairs = Vec::new();
    for a in &st.arms {
        if !store.exists(&a.arm.session) {
            continue;
        }
        for r in store.load(&a.arm.session)?.records {
            if let (Some(reply), Some(sha)) = (&r.reply, &r.prompt_sha256)
                && !reply.cached
                && let (Some(e), Some(p)) = (tokens_of.get(sha), reply.usage.prompt_tokens)
            {
                pairs.push(((*e as f64 * scale).round() as u64, p));
            }
        }
    }
    Ok(Calibration::of(pairs))
}

/// Prints the summary table (or JSON with the estimate and its check).
fn report(
    st: &SweepState,
    store: &Store,
    excluded: &BTreeSet<String>,
    est: Option<&Estimate>,
    calibration: Option<Calibration>,
    json: bool,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let s = summary::load(store, st, excluded)?;
    if json {
        let v = serde_json::json!({"summary": s, "estimate": est, "estimate_check": calibration});
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    for l in summary::table(&s) {
        writeln!(out, "{l}")?;
    }
    if let Some(c) = calibration {
        writeln!(out, "{}", c.line())?;
    }
    Ok(())
}
