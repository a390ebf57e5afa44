use controller::{Window, ActuatorWord};
use plant::{Oesophagus, Scene};
fn main() {
    let scene = Scene::default();
    for w in ["00000", "11000", "00011", "11100", "00100"] {
        let win = Window::parse(w).unwrap();
        let mut p = Oesophagus::new(&scene).unwrap();
        if w == "00000" { println!("residual {:?} disp {:?}", p.residual_forces(), &p.ring_displacements()[8..13]); }
        let t = std::time::Instant::now();
        let z0 = p.bolus_position().z;
        let mut s = p.sense();
        let mut e0 = p.energy().total();
        for _ in 0..scene.steps { let a = win.actuate(s, scene.rings); s = p.step(a).sensor; }
        let _ = ActuatorWord::RELAXED;
        println!("{w}: dz {:.12} sensor {:?} {:?} energy {} -> {}", p.bolus_position().z - z0, s, t.elapsed(), e0, p.energy().total());
        e0 = 0.0; let _ = e0;
    }
}
