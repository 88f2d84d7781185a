//! `limb reproduce`: the paper's study end to end, for all four populations and both
//! inertia conventions, as a self-contained Markdown report with SVG figures, GIFs of
//! three of its motions, and a JSON file of every number in it. The study itself, its numbers and its verdicts, is
//! `model_core::study`; this command renders it and writes the files.

mod animations;
mod json;
mod markdown;
mod measured_effort;

use crate::error::{CliError, CliResult};
use crate::output::{json_text, write_atomic};
use clap::Args;
use model_core::study::{reproduce_with_progress, Reproduction, StudyError, SECTIONS};
use std::path::PathBuf;

/// Arguments of `limb reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Directory for the report (created if missing): report.md, report.json, figures/.
    #[arg(long, default_value = "report")]
    pub out_dir: PathBuf,
}

/// The rendered report: Markdown, the report.json data, figures as (file name, svg).
pub struct Report {
    pub markdown: String,
    pub data: json::ReportData,
    pub figures: Vec<(String, String)>,
    /// The numbers of section 10 (measured walking against minimum effort).
    pub measured_effort: serde_json::Value,
}

impl From<StudyError> for CliError {
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Population(_) | StudyError::Parameter(_) => CliError::input(e.to_string()),
            _ => CliError::failure(e.to_string()),
        }
    }
}

/// Renders a reproduction: the figures first (the Markdown links them), then the text
/// and the JSON.
pub fn render(study: &Reproduction) -> CliResult<Report> {
    let mut figures = markdown::figures(study)?;
    let mut text = markdown::report(study);
    let measured = measured_effort::section()?;
    text.push_str(&measured.markdown);
    figures.push(measured.figure);
    Ok(Report {
        markdown: text,
        data: json::report_data(study),
        figures,
        measured_effort: measured.data,
    })
}

/// Runs the command.
pub fn run(args: &ReproduceArgs) -> CliResult {
    let started = std::time::Instant::now();
    // The study's sections, then the rendering and writing as the last step.
    let bar = crate::progress::Bar::new(SECTIONS.len() as u64 + 1, "reproduce", "sections");
    let study = reproduce_with_progress(&mut |section, done, _| {
        bar.say(&format!("reproduce: {section}"));
        bar.set(done as u64);
    })?;
    bar.say("reproduce: figures and report");
    let mut report = render(&study)?;
    let animations = animations::render(&study)?;
    report.markdown.push_str(&animations::section(&animations));
    let dir = &args.out_dir;
    std::fs::create_dir_all(dir.join("figures")).map_err(|e| {
        CliError::input(format!(
            "cannot create the report directory {}: {e}",
            dir.display()
        ))
    })?;
    for (name, svg) in &report.figures {
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    for a in &animations {
        write_atomic(&dir.join(&a.file), &a.gif)?;
    }
    let mut data = serde_json::to_value(&report.data)
        .map_err(|e| CliError::failure(format!("cannot serialise the report: {e}")))?;
    if let Some(obj) = data.as_object_mut() {
        obj.insert("measured_effort".into(), report.measured_effort.clone());
    }
    write_atomic(&dir.join("report.json"), json_text(&data)?.as_bytes())?;
    let path = dir.join("report.md");
    write_atomic(&path, report.markdown.as_bytes())?;
    bar.set(SECTIONS.len() as u64 + 1);
    bar.finish();
    println!(
        "limb: wrote {} ({} figures, {} animations, report.json) in {:.2} s",
        path.display(),
        report.figures.len(),
        animations.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
