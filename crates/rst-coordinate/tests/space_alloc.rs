//! The cooperative task space's pose and Jacobian methods allocate nothing once the space and
//! the output matrices exist, and neither does a step of either coordinator (the per-arm
//! `Cooperative`, the joint `CooperativeJoint` in both diagnostics modes, rate limited or not).
//! Its own test binary: it installs the counting allocator (counts are per thread).

use nalgebra::{DMatrix, Isometry3, Matrix6xX, Vector3};
use rst_coordinate::space::{
    pair_absolute_jacobian, pair_absolute_pose, pair_relative_jacobian, pair_relative_pose,
    CooperativeSpace,
};
use rst_coordinate::testing::{jac_in_world_into, Arms, ObjectSource, Outs};
use rst_coordinate::{Cooperative, CooperativeJoint, CoordinatedArm, JointParams, Params};
use rst_core::{
    Coordinator, Diagnostics, JointCoordinator, PoseJacobian, TaskCommand, Tick, Twist,
};
use rst_kinematics::{ArmModel, Kinematics};
use rst_testkit::alloc::{count_allocations, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

/// `n` joint vectors spread over the model's range.
fn poses(arm: &ArmModel, n: usize, phase: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|k| {
            arm.joints()
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let t = ((k * 7 + i * 3 + phase) % 11) as f64 / 10.0;
                    j.low_rad.max(-3.0) + t * (j.high_rad.min(3.0) - j.low_rad.max(-3.0))
                })
                .collect()
        })
        .collect()
}

/// Three arms: a K-1607, a Panda and a K-1607, and their bases in `world`.
fn three_arms() -> ([ArmModel; 3], [Isometry3<f64>; 3]) {
    let k1607 = rst_testkit::k1607();
    let panda = ArmModel::from_ron_file(rst_testkit::arm_path("franka_panda.ron"))
        .expect("shipped Panda loads");
    let bases = [
        Isometry3::new(Vector3::new(0.0, 0.6, 0.0), Vector3::new(0.0, 0.0, 0.3)),
        Isometry3::new(Vector3::new(0.0, -0.6, 0.0), Vector3::new(0.0, 0.0, -0.4)),
        Isometry3::new(Vector3::new(0.8, 0.0, 0.2), Vector3::new(0.1, 0.0, 3.0)),
    ];
    ([k1607.clone(), panda, k1607], bases)
}

/// Three arms (K-1607, Panda, K-1607) with general grasps at 50 poses: every pose and Jacobian
/// method of the space, and the pair functions, allocate nothing.
#[test]
fn space_poses_and_jacobians_allocate_nothing() {
    let (models, bases) = three_arms();
    let models = models.each_ref();
    let grasps = vec![
        Isometry3::new(Vector3::new(0.0, 0.2, 0.0), Vector3::new(1.5, 0.0, 0.0)),
        Isometry3::new(Vector3::new(0.0, -0.2, 0.0), Vector3::new(-1.5, 0.0, 0.0)),
        Isometry3::new(Vector3::new(0.2, 0.0, 0.05), Vector3::new(0.0, 1.0, 0.5)),
    ];
    let dofs: Vec<usize> = models.iter().map(|m| m.dof()).collect();
    let mut space = CooperativeSpace::new(grasps, &dofs).expect("valid space");
    let mut kin: Vec<Kinematics> = models.iter().map(|m| Kinematics::new(m)).collect();
    let per_arm: Vec<Vec<Vec<f64>>> = models
        .iter()
        .enumerate()
        .map(|(i, m)| poses(m, 50, i))
        .collect();
    // cycles[k][i]: arm i's joints in cycle k
    let cycles: Vec<Vec<&[f64]>> = (0..50)
        .map(|k| per_arm.iter().map(|q| q[k].as_slice()).collect())
        .collect();
    let mut por = [Isometry3::identity(); 3];
    let mut jac_world = [
        Matrix6xX::zeros(dofs[0]),
        Matrix6xX::zeros(dofs[1]),
        Matrix6xX::zeros(dofs[2]),
    ];
    let mut out = space.jacobian_zeros();
    let mut pair_out = DMatrix::zeros(6, dofs[0] + dofs[1]);

    let (sum, count) = count_allocations(|| {
        let mut sum = 0.0;
        for cycle in &cycles {
            for (i, q) in cycle.iter().enumerate() {
                kin[i].update(models[i], q).expect("valid pose");
                por[i] = bases[i] * kin[i].base_from_por();
                jac_in_world_into(&bases[i], kin[i].jacobian(), &mut jac_world[i]);
            }
            let refs = [&jac_world[0], &jac_world[1], &jac_world[2]];
            let abs = space.absolute_pose(&por);
            sum += abs.translation.vector.x + space.object_estimate(2, &por[2]).rotation.w;
            sum += space.held_relative(1).translation.vector.y;
            sum += space.grasp_target(&abs, 2).translation.vector.z;
            space
                .absolute_jacobian(&por, &refs, &mut out)
                .expect("shapes match");
            sum += out[(5, 3)];
            for i in 1..3 {
                sum += space.relative_pose(&por, i).translation.vector.x;
                space
                    .relative_jacobian(&por, &refs, i, &mut out)
                    .expect("shapes match");
                sum += out[(0, 1)];
            }
            sum += pair_absolute_pose(&por[0], &por[1]).rotation.i;
            sum += pair_relative_pose(&por[0], &por[1]).rotation.j;
            pair_absolute_jacobian(&por[0], refs[0], &por[1], refs[1], &mut pair_out)
                .expect("shapes match");
            sum += pair_out[(4, 9)];
            pair_relative_jacobian(&por[0], refs[0], &por[1], refs[1], &mut pair_out)
                .expect("shapes match");
            sum += pair_out[(2, 2)];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(count, 0, "the space allocated {count} times in 50 cycles");
}

/// The counter sees allocations (the test above could fail).
#[test]
fn counter_counts_an_allocation() {
    let (space, count) = count_allocations(|| {
        CooperativeSpace::new(vec![Isometry3::identity(); 2], &[7, 7]).expect("valid space")
    });
    assert_eq!(space.arms(), 2);
    assert!(count >= 1);
}

/// Three arms (K-1607, Panda, K-1607) holding one object, stepped over 50 poses near their
/// grasps by both coordinators: no step allocates, with exact or cheap diagnostics, with the
/// rates scaled to their limits or not, with weights and damping.
#[test]
fn coordinator_steps_allocate_nothing() {
    let (models, bases) = three_arms();
    let models = models.each_ref();
    let dofs: Vec<usize> = models.iter().map(|m| m.dof()).collect();
    let per_arm: Vec<Vec<Vec<f64>>> = models
        .iter()
        .enumerate()
        .map(|(i, m)| poses(m, 50, i))
        .collect();
    // kinematics of every cycle, and grasps that hold the object at the first cycle's poses
    let cycles: Vec<Vec<PoseJacobian>> = (0..50)
        .map(|k| {
            (0..3)
                .map(|i| {
                    rst_testkit::pose_jacobian(
                        models[i],
                        &nalgebra::DVector::from_column_slice(&per_arm[i][k]),
                    )
                })
                .collect()
        })
        .collect();
    let por0: Vec<Isometry3<f64>> = (0..3)
        .map(|i| bases[i] * cycles[0][i].base_from_por)
        .collect();
    let object = Isometry3::from_parts(por0[0].translation, por0[1].rotation);
    let arms: Vec<CoordinatedArm> = (0..3)
        .map(|i| CoordinatedArm {
            id: format!("arm{i}"),
            dof: dofs[i],
            world_from_base: bases[i],
            object_from_grasp: object.inverse() * por0[i],
        })
        .collect();
    // the grasp bound never trips: the step runs to its end every cycle
    let params = Params {
        max_grasp_error_m: 1e3,
        max_grasp_error_rad: 10.0,
        ..Params::default()
    };
    let joint_params = JointParams {
        damping: 1e-3,
        weights: Some(dofs.iter().map(|&n| vec![1.5; n]).collect()),
    };
    // the object's twist swings with time
    let source = ObjectSource {
        twist: Twist::new(0.0, -0.01, 0.015, 0.05, 0.0, -0.03),
        swing: Twist::new(0.02, 0.0, 0.0, 0.0, 0.02, 0.0),
    };
    let mut per_arm_form =
        Cooperative::new(arms.clone(), Box::new(source), &params).expect("valid");
    let mut joint_forms: Vec<CooperativeJoint> =
        [(0.2, Diagnostics::Cheap), (1e9, Diagnostics::Exact)]
            .into_iter()
            .map(|(limit, diagnostics)| {
                let limits = dofs.iter().map(|&n| vec![limit; n]).collect();
                let mut c = CooperativeJoint::new(
                    arms.clone(),
                    limits,
                    Box::new(source),
                    &params,
                    &joint_params,
                )
                .expect("valid");
                c.set_diagnostics(diagnostics);
                c
            })
            .collect();
    let mut inputs = Arms::with_kinematics(cycles[0].clone());
    let mut out = Outs::new(&dofs);
    let mut object = TaskCommand::default();

    let (sum, count) = count_allocations(|| {
        let mut sum = 0.0;
        for (k, kinematics) in cycles.iter().enumerate() {
            for (dst, src) in inputs.kinematics.iter_mut().zip(kinematics) {
                dst.base_from_por = src.base_from_por;
                dst.jac_por_in_base.copy_from(&src.jac_por_in_base);
            }
            let tick = Tick::new(k as u64, 0.01);
            Coordinator::step(&mut per_arm_form, &tick, &inputs, &mut object, &mut out)
                .expect("a step");
            sum += out.commands[2].twist_por_in_base[1];
            for c in &mut joint_forms {
                JointCoordinator::step(c, &tick, &inputs, &mut object, &mut out).expect("a step");
                sum += out.joints[1].qd[3] + out.joints[2].diagnostics.sigma_min;
                sum += out.commands[0].twist_por_in_base[4];
            }
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(
        count, 0,
        "the coordinators allocated {count} times in 50 cycles"
    );
    // both joint forms ran their whole solve: the limited one scaled its rates
    assert!(out.joints[0].diagnostics.rate_scale == 1.0);
    let mut c = joint_forms.remove(0);
    JointCoordinator::step(&mut c, &Tick::new(50, 0.01), &inputs, &mut object, &mut out)
        .expect("a step");
    assert!(out.joints[0].diagnostics.rate_scale < 1.0);
}
