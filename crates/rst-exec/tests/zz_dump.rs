use crate::common::*;
use rst_core::*;
use rst_exec::*;
struct J(usize);
impl Module for J { fn kind(&self) -> &'static str { "j" } }
impl JointCoordinator for J {
    fn arms(&self) -> usize { self.0 }
    fn step(&mut self, _: &Tick, _: &dyn CoordinatedInputs, _: &mut TaskCommand, _: &mut dyn CoordinatedJointOutputs) -> Result<(), ModuleError> { Ok(()) }
}
#[test]
fn zz_dump() {
    let mut out = String::new();
    let mut g = GraphBuilder::new();
    mock_arm("a", 3, 1.0, ArmSpec::default()).add_to(&mut g);
    mock_arm("b", 2, 1.0, ArmSpec::default()).add_to(&mut g);
    out += &g.tmp_dump();
    let mut g = GraphBuilder::new();
    CooperativeModules::new(Box::new(PullCoordinator::new(2)), vec![coordinated_arm("a", 3, 1.0, ArmSpec::default()), coordinated_arm("b", 2, 1.0, ArmSpec::default())]).add_to(&mut g).unwrap();
    out += &g.tmp_dump();
    let mut g = GraphBuilder::new();
    let arm = |id: &str, dof| { let ArmModules { id, dof, kinematics, plant, .. } = mock_arm(id, dof, 1.0, ArmSpec::default()); JointCoordinatedArm::new(id, dof, kinematics, plant) };
    JointCooperativeModules::new(Box::new(J(2)), vec![arm("a", 3), arm("b", 2)]).add_to(&mut g).unwrap();
    out += &g.tmp_dump();
    std::fs::write(std::env::var("DUMP").unwrap(), out).unwrap();
}
