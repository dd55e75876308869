//! What the pipeline tests share: running an experiment file, finding committed cache entries
//! and checking figure files.

use std::path::{Path, PathBuf};

use gaitlab::cli::{execute, pipeline::pipeline};

/// `gaitlab --results <results> run <experiment> --no-progress <extra...>`; panics with the log.
#[allow(dead_code)] // not every test binary that includes `common` runs an experiment in-process
pub fn run_experiment(results: &Path, experiment: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "gaitlab".to_string(),
        "--results".into(),
        results.display().to_string(),
        "run".into(),
        experiment.into(),
        "--no-progress".into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let mut out = Vec::new();
    execute(args, &pipeline(), &mut out).unwrap_or_else(|e| {
        panic!(
            "{experiment} failed: {e}\n{}",
            String::from_utf8_lossy(&out)
        )
    });
    String::from_utf8_lossy(&out).into_owned()
}

/// `gaitlab episode --robot <robot> --controller policy --policy <dir> --vx 0.2 --seconds
/// <seconds> <extra...> --json`; the JSON report's bytes, or the CLI error.
#[allow(dead_code)] // each test binary compiles this module; not all of them run episodes
pub fn policy_episode(
    robot: &str,
    policy: &Path,
    seconds: &str,
    extra: &[&str],
) -> Result<Vec<u8>, gaitlab::cli::CliError> {
    let policy = policy.display().to_string();
    let mut args = vec![
        "gaitlab",
        "episode",
        "--robot",
        robot,
        "--controller",
        "policy",
        "--policy",
        &policy,
        "--vx",
        "0.2",
        "--seconds",
        seconds,
    ];
    args.extend(extra);
    args.push("--json");
    let mut out = Vec::new();
    execute(args, &pipeline(), &mut out).map(|_| out)
}

/// Committed entries (those with a manifest) of `stage` in the cache, sorted.
#[allow(dead_code)] // each test binary compiles this module; not all of them read the cache
pub fn entries(results: &Path, stage: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(results.join("cache").join(stage))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.join("manifest.json").exists())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Asserts `path` is a decodable, non-blank PNG larger than 200 x 200 pixels.
#[allow(dead_code)] // not every test binary that includes `common` checks figures
pub fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(info.width > 200 && info.height > 200, "{}", path.display());
    let distinct: std::collections::BTreeSet<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
    assert!(distinct.len() > 20, "{} looks blank", path.display());
}

/// Asserts `path` is a complete SVG document with text.
#[allow(dead_code)]
pub fn assert_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.contains("<svg") && text.contains("<text"),
        "{}",
        path.display()
    );
    assert!(
        text.trim_end().ends_with("</svg>"),
        "{} is truncated",
        path.display()
    );
}

/// Every file below `dir`, relative path -> bytes.
#[allow(dead_code)] // only the tests that compare whole folders use it
pub fn files(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut std::collections::BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).expect("a readable folder").flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).expect("below base").to_path_buf();
                out.insert(rel, std::fs::read(&p).expect("a readable file"));
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}
