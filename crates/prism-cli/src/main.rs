//! The `prism` command: renders pbrt-v4 scenes with the prism library.
//!
//! `prism` alone renders the embedded demo scene to prism.png and prism.exr;
//! `prism render SCENE` renders a file. Scene errors exit with code 2.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use prism::imageio::{write_exr_spectral, write_image, RgbImage, SpectralLayers};
use prism::render::{render, RenderOptions, RenderStats};
use prism::scene::builder::{load_file, load_str, LoadOptions, Loaded};
use prism::scene::SceneError;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const DEMO_SCENE: &str = include_str!("../../../scenes/demo.pbrt");

#[derive(Parser)]
#[command(
    name = "prism",
    version,
    about = "A physically based spectral renderer for pbrt-v4 scenes"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Render a pbrt-v4 scene file.
    Render(RenderArgs),
    /// Describe a scene: what it holds and which of its features prism lacks.
    Info(InfoArgs),
}

#[derive(clap::Args, Clone, Default)]
struct InfoArgs {
    /// The scene file (pbrt-v4 format).
    scene: PathBuf,
}

#[derive(clap::Args, Clone, Default)]
struct RenderArgs {
    /// The scene file (pbrt-v4 format).
    scene: PathBuf,
    /// Output image: .exr (linear float) or .png (sRGB). Default: the Film's filename.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (overrides the Sampler's pixelsamples).
    #[arg(long)]
    spp: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Sampler seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Image size WxH (overrides the Film's resolution).
    #[arg(long, value_parser = parse_resolution)]
    resolution: Option<(u32, u32)>,
    /// Stop after this many seconds with the samples taken so far.
    #[arg(long)]
    time: Option<f64>,
    /// Unknown directives and parameters are warnings instead of errors.
    #[arg(long)]
    lenient: bool,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    /// Render one path at a time even where the wavefront integrator covers the scene
    /// (the same estimator; for comparisons).
    #[arg(long)]
    scalar: bool,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 640x480")?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width \"{w}\""))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height \"{h}\""))?;
    if w == 0 || h == 0 {
        return Err("resolution must be positive".into());
    }
    Ok((w, h))
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run_demo(),
        Some(Command::Render(args)) => run_render(&args),
        Some(Command::Info(args)) => run_info(&args),
    };
    if let Err(e) = result {
        if let Some(se) = e.downcast_ref::<SceneError>() {
            eprintln!("prism: {se}");
            std::process::exit(2);
        }
        eprintln!("prism: {e:#}");
        std::process::exit(1);
    }
}

fn load_options(a: &RenderArgs) -> LoadOptions {
    LoadOptions {
        lenient: a.lenient,
        resolution: a.resolution,
        spp: a.spp,
        seed: a.seed,
        survey: false,
    }
}

/// Loads leniently, skipping what prism lacks, and prints what was found.
fn run_info(args: &InfoArgs) -> Result<()> {
    let t0 = Instant::now();
    let opts = LoadOptions {
        lenient: true,
        survey: true,
        ..Default::default()
    };
    let loaded = load_file(&args.scene, opts)?;
    println!(
        "scene:      {} (loaded in {:.2} s)",
        args.scene.display(),
        t0.elapsed().as_secs_f64()
    );
    print!("{}", prism::scene::info::describe(&loaded));
    Ok(())
}

fn run_demo() -> Result<()> {
    let args = RenderArgs::default();
    let loaded = load_str(
        DEMO_SCENE,
        "<demo scene>",
        Path::new("."),
        load_options(&args),
    )?;
    let (img, _) = render_loaded(loaded, &args)?;
    for out in ["prism.png", "prism.exr"] {
        write_image(Path::new(out), &img)?;
        eprintln!("wrote {out}");
    }
    Ok(())
}

fn run_render(args: &RenderArgs) -> Result<()> {
    let t0 = Instant::now();
    let loaded = load_file(&args.scene, load_options(args))?;
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| loaded.scene.settings.filename.clone());
    if !args.quiet {
        eprintln!(
            "loaded {} in {:.2} s",
            args.scene.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    let (img, spectral) = render_loaded(loaded, args)?;
    let is_exr = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    match &spectral {
        Some(layers) if is_exr => write_exr_spectral(&out, &img, layers),
        _ => {
            if spectral.is_some() && !args.quiet {
                eprintln!(
                    "prism: warning: Film \"spectral\" writes its wavelength buckets to EXR only; {} gets RGB",
                    out.display()
                );
            }
            write_image(&out, &img)
        }
    }
    .with_context(|| format!("writing {}", out.display()))?;
    if !args.quiet {
        eprintln!(
            "wrote {} ({:.2} s in all)",
            out.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// Renders the scene: the RGB image, and a spectral film's wavelength buckets.
fn render_loaded(loaded: Loaded, args: &RenderArgs) -> Result<(RgbImage, Option<SpectralLayers>)> {
    for w in &loaded.warnings {
        eprintln!("prism: warning: {w}");
    }
    let mut scene = loaded.scene;
    scene.settings.wavefront &= !args.scalar;
    let threads = args.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")?;
    let cancel = Arc::new(AtomicBool::new(false));
    {
        let c = cancel.clone();
        // A second Ctrl-C exits at once.
        let _ = ctrlc::set_handler(move || {
            if c.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: finishing the tiles in flight and writing the image so far");
        });
    }
    let opts = RenderOptions {
        spp: scene.settings.spp,
        seed: scene.settings.seed,
        time_limit: args.time.map(Duration::from_secs_f64),
    };
    let (w, h) = scene.settings.image_size();
    let total = w as u64 * h as u64 * opts.spp as u64;
    let terminal = std::io::stderr().is_terminal() && !args.quiet;
    let bar = terminal.then(|| {
        let b = ProgressBar::new(total);
        b.set_style(
            ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {human_pos}/{human_len} samples, eta {eta}",
            )
            .expect("valid progress template"),
        );
        b
    });
    let last_line = Mutex::new(0u64);
    let quiet = args.quiet;
    let progress = |done: u64, total: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        } else if !quiet {
            // Plain lines every 10% when not on a terminal.
            let decile = done * 10 / total.max(1);
            let mut last = last_line.lock().expect("progress lock");
            if decile > *last {
                *last = decile;
                eprintln!("{}% ({done}/{total} samples)", decile * 10);
            }
        }
    };
    let (film, stats) = pool.install(|| render(&scene, &opts, &progress, &cancel));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !args.quiet {
        eprintln!("{}", summary(w, h, &stats));
    }
    let spectral = film.spectral.as_ref().map(|b| SpectralLayers {
        names: (0..b.settings.buckets as usize)
            .map(|k| b.settings.channel_name(k))
            .collect(),
        values: b.values(),
    });
    Ok((
        RgbImage {
            width: w,
            height: h,
            pixels: film.to_rgb(1.0),
        },
        spectral,
    ))
}

fn summary(w: u32, h: u32, s: &RenderStats) -> String {
    let secs = s.seconds.max(1e-9);
    let mut line = format!(
        "rendered {w}x{h}, {} samples ({} spp{}) in {:.2} s: {:.3} Msamples/s, {:.2} Mrays/s",
        s.samples,
        s.spp_done,
        if s.interrupted { ", interrupted" } else { "" },
        s.seconds,
        s.samples as f64 / secs / 1e6,
        s.rays as f64 / secs / 1e6,
    );
    if s.non_finite > 0 {
        line.push_str(&format!("; {} non-finite samples dropped", s.non_finite));
    }
    if let Some((secs, bytes)) = s.light_map {
        line.push_str(&format!(
            "\nlight map: built in {secs:.2} s, {:.1} MiB",
            bytes as f64 / (1024.0 * 1024.0)
        ));
    }
    if let Some(p) = &s.photons {
        line.push_str(&format!(
            "\nphotons: {} emitted ({:.3} M/s over {:.2} s of photon passes), {} stored on surfaces, {} in media; maps up to {:.1} MiB",
            p.photons_emitted,
            p.photons_emitted as f64 / p.photon_seconds.max(1e-9) / 1e6,
            p.photon_seconds,
            p.surface_photons,
            if p.beams > 0 {
                format!("{} beams", p.beams)
            } else {
                p.volume_photons.to_string()
            },
            p.map_bytes as f64 / (1024.0 * 1024.0),
        ));
        if p.dispersive > 0 {
            line.push_str(&format!(
                "; {} camera samples could not gather photons at their diffuse surface (seen through dispersive glass: path-traced from there, or ended in scenes with media; or through a wavelength-dependent sampling decision: ended)",
                p.dispersive
            ));
        }
    }
    line
}
