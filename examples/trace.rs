use mjgrasp::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let h5 = std::path::Path::new(&args[1]);
    let idx: usize = args[2].parse().unwrap();
    let mut proto = sim::protocol::Protocol::preset(&args[3]).unwrap();
    let mut v = serde_json::to_value(&proto).unwrap();
    for kv in args[4..].iter() { let (k, val) = kv.split_once('=').unwrap(); let mut cur = &mut v; for part in k.split('.') { cur = if let Ok(i) = part.parse::<usize>() { &mut cur[i] } else { &mut cur[part] }; } *cur = serde_json::from_str(val).unwrap(); }
    proto = serde_json::from_value(v).unwrap();
    let src = inputs::acronym::AcronymObject::read(h5, std::path::Path::new("/work/shared/acronym")).unwrap();
    let label = src.labels.as_ref().map(|l| l[idx]);
    let obj = object::PreparedObject::load(src, &Default::default(), Some(std::path::Path::new("/root/.cache/mjgrasp"))).unwrap();
    let world = obj.world(&proto).unwrap();
    let mut data = world.new_data();
    let out = sim::trial::run_trial(&world, &mut data, &proto, &obj.source.grasps[idx]);
    println!("label {label:?} {out:?}");
}
