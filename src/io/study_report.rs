//! `report.html` for a study (a grid sweep, a Monte-Carlo sweep, a merge of shards, a controller
//! comparison): the study's `report.md` rendered, its figures inline, the data files beside it
//! linked by relative path, and the command that produced it. Self-contained like a run's page
//! (nothing is loaded from the network) and checked by the same inline script.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::io::html::{SELF_CHECK, STYLE, esc, figure};
use crate::io::output::{OutputError, write_atomically};

/// The pictures a study page embeds when they are in the directory, with their captions.
const PICTURES: &[(&str, &str)] = &[
    (
        "sweep.png",
        "The sweep: the metric over the varied parameters, the tolerance, diverged cases by cause.",
    ),
    (
        "leaderboard.png",
        "Margin of each law on each parameter and its Monte-Carlo success.",
    ),
    (
        "benchmark.png",
        "Success fraction of each row in each category of the benchmark, with its interval.",
    ),
];

/// The data files a study page links to when they are in the directory.
const DATA: &[(&str, &str)] = &[
    ("sweep.csv", "every case: parameters, metrics, class, cause"),
    ("sweep.json", "the same table with the sweep's description"),
    (
        "cases.jsonl",
        "the journal, one case per line as it finished",
    ),
    (
        "sweep-meta.json",
        "the grid or the draws, the scenario, the criteria",
    ),
    ("leaderboard.csv", "one row per law and parameter"),
    (
        "leaderboard.json",
        "the leaderboard with its brackets and intervals",
    ),
    ("report.md", "this report as Markdown"),
    ("leaderboard.md", "this report as Markdown"),
    (
        "results.jsonl",
        "every unit of the benchmark (case or margin search, by row) in suite order",
    ),
    (
        "benchmark-meta.json",
        "the suite's name, version and hashes, the rows, the provenance",
    ),
];

/// Writes `dir/report.html` from `dir/report.md` and the study's figures. `title` heads the
/// page; `command` is the command line that produced the study; `written` are the files the
/// study wrote: only those are embedded or linked (another command's files in the folder are
/// not this study's).
///
/// # Errors
/// [`OutputError::Io`] naming `report.md` when it cannot be read, or `report.html` when it
/// cannot be written.
pub fn write_study_report(
    dir: &Path,
    title: &str,
    command: &str,
    written: &[PathBuf],
) -> Result<PathBuf, OutputError> {
    let md_path = dir.join("report.md");
    let io = |error| OutputError::Io {
        path: md_path.clone(),
        error,
    };
    let markdown = crate::io::files::read_text_bounded(&md_path, crate::io::files::PAGE_PART_LIMIT)
        .map_err(io)?
        .ok_or_else(|| io(std::io::ErrorKind::NotFound.into()))?;
    let path = dir.join("report.html");
    let ours = |f: &str| {
        written
            .iter()
            .any(|w| w.file_name().is_some_and(|n| n == f))
    };
    let page = study_page(dir, title, command, &markdown, &ours);
    write_atomically(&path, page.as_bytes()).map_err(|error| OutputError::Io {
        path: path.clone(),
        error,
    })?;
    Ok(path)
}

fn study_page(
    dir: &Path,
    title: &str,
    command: &str,
    markdown: &str,
    ours: &dyn Fn(&str) -> bool,
) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>cosim: {}</title><style>{STYLE}</style></head><body>\n<h1>{}</h1>\n",
        esc(title),
        esc(title)
    );
    let _ = write!(
        h,
        "<h2>Reproduce</h2>\n<pre class=\"cmd\">{}</pre>\n",
        esc(command)
    );
    for (file, caption) in PICTURES.iter().filter(|(f, _)| ours(f)) {
        if let Some(f) = figure(dir, file, caption) {
            h.push_str(&f);
        }
    }
    // The Markdown is the study's own, with input quoted by io::markdown's rule; the renderer
    // drops links and images and escapes raw HTML all the same.
    h.push_str(&crate::io::markdown::to_html(markdown));
    let present: Vec<_> = DATA
        .iter()
        .filter(|(f, _)| ours(f) && dir.join(f).is_file())
        .collect();
    if !present.is_empty() {
        h.push_str("<h2>Files</h2>\n<ul>\n");
        for (f, what) in present {
            let _ = writeln!(
                h,
                "<li><a href=\"{}\">{}</a>: {}</li>",
                esc(f),
                esc(f),
                esc(what)
            );
        }
        h.push_str("</ul>\n");
    }
    let _ = write!(h, "<script>{SELF_CHECK}</script>\n</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_tables_render_and_html_in_it_is_escaped() {
        let dir = std::env::temp_dir().join(format!("cosim-study-page-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("sweep.csv"), "case\n0\n").unwrap();
        let md = "# Sweep report\n\n| case | class |\n|---|---|\n| 0 | <b>x</b> |\n";
        let page = study_page(&dir, "sweep", "cosim sweep --vary a=1,2", md, &|f| {
            f == "sweep.csv"
        });
        assert!(page.contains("<table>"), "{page}");
        assert!(page.contains("<td>&lt;b&gt;x&lt;/b&gt;</td>"), "{page}");
        assert!(page.contains("<a href=\"sweep.csv\">"), "{page}");
        assert!(!page.contains("leaderboard.csv"), "{page}");
        assert!(page.contains("cosim sweep --vary a=1,2"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
