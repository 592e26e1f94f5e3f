//! The summary table that `rst-sim SCENARIO.ron` prints at the end of a run.

use super::outcome::RunResult;
use std::io::Write;

/// Print the summary table.
pub fn print_summary(out: &mut dyn Write, r: &RunResult) -> std::io::Result<()> {
    let s = &r.summary;
    writeln!(
        out,
        "scenario {}  seed {}  {:.3} Hz  {} cycles  {:.3} s sim time",
        s.scenario, s.seed, s.rate_hz, s.ticks, s.sim_time_s
    )?;
    writeln!(out, "ended: {}", end_line(r))?;
    if let Some(p) = &r.output {
        match &r.record_report {
            Some(rr) => writeln!(
                out,
                "recorded {} ({} messages, {} chunks)",
                p.display(),
                rr.messages,
                rr.chunks
            )?,
            None => writeln!(
                out,
                "recording {} incomplete: {}",
                p.display(),
                r.record_error.as_deref().unwrap_or("not finished")
            )?,
        }
    }
    writeln!(out)?;
    writeln!(
        out,
        "{:<10} {:<12} {:>10} {:>12} {:>12} {:>10} {:>15} {:>14}",
        "arm",
        "status",
        "arrival s",
        "pos err mm",
        "att err deg",
        "stop hits",
        "limited cycles",
        "damped cycles"
    )?;
    for a in &s.arms {
        writeln!(
            out,
            "{:<10} {:<12} {:>10} {:>12} {:>12} {:>10} {:>15} {:>14}",
            a.id,
            a.status,
            a.arrival_time_s
                .map(|t| format!("{t:.2}"))
                .unwrap_or_else(|| "-".into()),
            a.final_position_error_m
                .map(|e| format!("{:.3}", e * 1e3))
                .unwrap_or_else(|| "-".into()),
            a.final_angle_error_rad
                .map(|e| format!("{:.4}", e.to_degrees()))
                .unwrap_or_else(|| "-".into()),
            a.hit_stop.iter().sum::<u64>(),
            a.plant_rate_limited_cycles + a.resolver_rate_scaled_cycles,
            a.damped_cycles,
        )?;
    }
    writeln!(out)?;
    writeln!(out, "joint travel [deg]")?;
    let joints = s
        .arms
        .iter()
        .map(|a| a.joint_travel_rad.len())
        .max()
        .unwrap_or(0);
    write!(out, "{:<10}", "arm")?;
    for j in 1..=joints {
        write!(out, " {:>8}", format!("j{j}"))?;
    }
    writeln!(out)?;
    for a in &s.arms {
        write!(out, "{:<10}", a.id)?;
        for t in &a.joint_travel_rad {
            write!(out, " {:>8.2}", t.to_degrees())?;
        }
        writeln!(out)?;
    }
    if let Some(o) = &s.object {
        writeln!(out)?;
        let arrival = o
            .arrival_time_s
            .map_or_else(|| "-".to_string(), |t| format!("{t:.2} s"));
        let mm = |e: Option<f64>| e.map_or_else(|| "-".into(), |e| format!("{:.3}", e * 1e3));
        let deg =
            |e: Option<f64>| e.map_or_else(|| "-".into(), |e| format!("{:.4}", e.to_degrees()));
        writeln!(
            out,
            "object: {}, arrival {arrival}, error from its goal {} mm, {} deg",
            o.status,
            mm(o.final_position_error_m),
            deg(o.final_angle_error_rad)
        )?;
    }
    if let Some(c) = &s.coordination {
        if s.object.is_none() {
            writeln!(out)?;
        }
        match &c.grasps {
            // arms holding one object: the error that matters is the grasps'
            Some(g) => writeln!(
                out,
                "relative grasp error: position max {:.3} mm (rms {:.3} mm), attitude max {:.4} deg (rms {:.4} deg)",
                g.max_position_m * 1e3,
                g.rms_position_m * 1e3,
                g.max_attitude_rad.to_degrees(),
                g.rms_attitude_rad.to_degrees()
            )?,
            None => writeln!(
                out,
                "inter-arm POR error: position max {:.3} mm (rms {:.3} mm), attitude max {:.4} deg (rms {:.4} deg)",
                c.max_position_m * 1e3,
                c.rms_position_m * 1e3,
                c.max_attitude_rad.to_degrees(),
                c.rms_attitude_rad.to_degrees()
            )?,
        }
    }
    let t = &r.report.timing;
    writeln!(out)?;
    writeln!(
        out,
        "timing: {:.3} s wall, {:.0} cycles/s ({:.1} x real time), cycle mean {:.2} us, max {:.2} us, overruns {}",
        t.wall_s,
        t.cycles_per_s,
        if t.wall_s > 0.0 { s.sim_time_s / t.wall_s } else { 0.0 },
        t.cycle.mean_s * 1e6,
        t.cycle.max_s * 1e6,
        t.overruns
    )?;
    for m in &t.modules {
        writeln!(
            out,
            "  {:<10} {:<9} {:<12} mean {:>8.2} us  p99 {:>8.2} us  max {:>8.2} us",
            m.arm,
            m.role.as_str(),
            m.kind,
            m.step.mean_s * 1e6,
            m.step.p99_s * 1e6,
            m.step.max_s * 1e6
        )?;
    }
    if let Some(j) = &t.start_jitter {
        writeln!(
            out,
            "  start jitter mean {:.1} us, p99 {:.1} us, max {:.1} us",
            j.mean_s * 1e6,
            j.p99_s * 1e6,
            j.max_s * 1e6
        )?;
    }
    if let (Some(p), Some(_)) = (&r.output, &r.record_report) {
        writeln!(out)?;
        writeln!(
            out,
            "open it in Foxglove: File > Open local file > {} (layout: Layout > Import from file > \
             tools/foxglove-layout.json)",
            p.display()
        )?;
    }
    Ok(())
}

/// What ended the run, as the summary line says it: "every arm arrived" when none stalled,
/// otherwise the executive's reason and the arms that did not arrive.
fn end_line(r: &RunResult) -> String {
    let s = &r.summary;
    let others: Vec<String> = s
        .arms
        .iter()
        .filter(|a| a.status != "arrived")
        .map(|a| format!("`{}` {}", a.id, a.status))
        .collect();
    match (&r.report.end, others.is_empty()) {
        (rst_exec::EndReason::AllTerminal, true) => "every arm arrived".into(),
        (_, true) => s.end.clone(),
        (_, false) => format!("{} ({})", s.end, others.join(", ")),
    }
}
