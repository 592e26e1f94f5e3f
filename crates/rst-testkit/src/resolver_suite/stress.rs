//! The suite's allocation and stress checks.

use super::{assert_finite_command, sample_poses, sample_twists, sigma_min, singular_poses};
use super::{suite_arms, Factory, SuiteOptions};
use crate::{k1607, ResolverDriver};
use rst_core::{JointCommand, JointState, ModuleError, Reasons, TaskCommand, TaskMask, Tick};
use rst_kinematics::jacobian;

/// After construction, a step allocates nothing: regular, singular, masked, rate-limited, at a
/// stop and non-finite inputs. The test binary must install
/// [`crate::alloc::CountingAllocator`] as its `#[global_allocator]` (checked).
pub fn allocation_free(make: Factory, _opts: &SuiteOptions) {
    let ((), probe) = crate::alloc::count_allocations(|| drop(std::hint::black_box(Box::new(1u8))));
    assert_eq!(
        probe, 1,
        "install rst_testkit::alloc::CountingAllocator as the global allocator of this test binary"
    );
    for arm in suite_arms() {
        let n = arm.dof();
        let mut r = make(&arm);
        let mut states: Vec<JointState> = sample_poses(&arm, 20, 81)
            .into_iter()
            .map(JointState::at_rest)
            .collect();
        states.extend(
            singular_poses(&arm, 5, 82)
                .into_iter()
                .map(JointState::at_rest),
        );
        let mut at_stop = JointState::at_rest(arm.centers());
        at_stop.q[1] = arm.joints()[1].high_rad;
        states.push(at_stop);
        let mut nan = JointState::at_rest(arm.centers());
        nan.q[0] = f64::NAN;
        states.push(nan);
        let twists = sample_twists(4, 83, 1.0);
        let mut cmds: Vec<TaskCommand> = Vec::new();
        for (k, t) in twists.iter().enumerate() {
            for mask in [TaskMask::FULL, TaskMask::POSITION, TaskMask::ORIENTATION] {
                cmds.push(TaskCommand {
                    twist_por_in_base: if k == 0 { t * 100.0 } else { *t },
                    mask,
                    ..TaskCommand::default()
                });
            }
        }
        let mut out = JointCommand::zeros(n);
        let tick = Tick::new(0, 0.08);
        let mut driver = ResolverDriver::new(&arm);
        r.start(&tick).expect("start");
        let (result, count) = crate::alloc::count_allocations(|| {
            for s in &states {
                for c in &cmds {
                    driver.step(r.as_mut(), &tick, c, s, &mut out)?;
                }
            }
            Ok::<(), ModuleError>(())
        });
        result.expect("steps succeed");
        assert_eq!(
            count,
            0,
            "{}: {count} allocations in {} steps",
            arm.name(),
            states.len() * cmds.len()
        );
    }
}

/// Stress: `count` K-1607 poses, a quarter random, a quarter on the singular family
/// `q4 = q6 = 0`, a quarter within 1e-12 to 1e-3 rad of it, and a quarter near the all-zero pose
/// or the `|q3| = 90 deg` family, with twists up to 10 m/s and every task mask class. No panic,
/// no error, no NaN or infinite rate or diagnostic, rates within limits; poses whose Jacobian
/// is singular (`sigma_min < 1e-9`, every 100th pose checked by an independent SVD) are
/// flagged `near_singular` with a reported condition number above 1e6. Returns the number of poses flagged `near_singular`.
pub fn stress_k1607(make: Factory, count: usize) -> usize {
    let arm = k1607();
    let mut r = make(&arm);
    let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
    let chunk = 1000.min(count.max(1));
    let mut flagged = 0;
    let mut state = JointState::zeros(7);
    let mut out = JointCommand::zeros(7);
    let tick = Tick::new(0, 0.08);
    let mut driver = ResolverDriver::new(&arm);
    let mut done = 0;
    let mut seed = 1000;
    while done < count {
        let base = sample_poses(&arm, chunk, seed);
        let other = sample_poses(&arm, chunk, seed + 1);
        let twists = sample_twists(chunk, seed + 2, 1.0);
        seed += 3;
        for k in 0..chunk.min(count - done) {
            let mut q = base[k].clone();
            let eps = 10f64.powi(-3 - (k % 10) as i32);
            match done % 4 {
                0 => {}
                1 => {
                    q[3] = 0.0;
                    q[5] = 0.0;
                }
                2 => {
                    q[3] = -eps * (0.5 + 0.5 * (other[k][0].sin()).abs());
                    q[5] = -eps * (0.5 + 0.5 * (other[k][2].cos()).abs());
                }
                _ => {
                    if k % 2 == 0 {
                        for (i, qi) in q.iter_mut().enumerate() {
                            *qi = eps * other[k][i].sin();
                        }
                    } else {
                        q[2] = std::f64::consts::FRAC_PI_2
                            * if other[k][0] > 0.0 { 1.0 } else { -1.0 };
                        q[1] = std::f64::consts::FRAC_PI_2 + eps * other[k][1].sin();
                        q[3] = -std::f64::consts::FRAC_PI_2 + eps * other[k][3].sin();
                        q[5] = -std::f64::consts::FRAC_PI_2 + eps * other[k][5].sin();
                    }
                }
            }
            for (i, j) in arm.joints().iter().enumerate() {
                q[i] = q[i].clamp(j.low_rad, j.high_rad);
            }
            let twist = twists[k] * 10f64.powi((k % 3) as i32 - 1);
            let mask = match k % 5 {
                3 => TaskMask::POSITION,
                4 => TaskMask::ORIENTATION,
                _ => TaskMask::FULL,
            };
            state.q.copy_from(&q);
            let cmd = TaskCommand {
                twist_por_in_base: twist,
                mask,
                ..TaskCommand::default()
            };
            driver
                .step(r.as_mut(), &tick, &cmd, &state, &mut out)
                .unwrap_or_else(|e| panic!("step failed at q = {q:?}: {e}"));
            assert_finite_command(&arm, &q, &out);
            for (v, lim) in out.qd.iter().zip(&limits) {
                assert!(
                    v.abs() <= lim * (1.0 + 1e-12),
                    "rate {v} above {lim} at q = {q:?}"
                );
            }
            let d = &out.diagnostics;
            if d.reasons.contains(Reasons::NEAR_SINGULAR) {
                flagged += 1;
            }
            if done % 100 == 1 && mask == TaskMask::FULL {
                let jac = jacobian(&arm, q.as_slice()).expect("finite");
                if sigma_min(&jac) < 1e-9 {
                    assert!(
                        d.reasons.contains(Reasons::NEAR_SINGULAR) && d.condition > 1e6,
                        "singular pose {q:?} not flagged: {:?}, condition {}",
                        d.reasons.names().collect::<Vec<_>>(),
                        d.condition
                    );
                }
            }
            done += 1;
        }
    }
    flagged
}
