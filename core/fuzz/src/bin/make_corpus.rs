//! Writes the seed corpus of `model_load` (valid models, as raw files and as
//! payloads behind the header-rebuild flag) to `corpus/model_load/`, and of
//! `model_mutate` (one no-op input per seed) to `corpus/model_mutate/`,
//! after running every seed through `check_file`.

use std::fs;

fn main() -> std::io::Result<()> {
    let seeds = svrl_core_fuzz::seed_models();
    fs::create_dir_all("corpus/model_load")?;
    fs::create_dir_all("corpus/model_mutate")?;
    let obs: Vec<u8> = [0.5f32, -1.0, 2.0, 0.25]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    for (i, file) in seeds.iter().enumerate() {
        // Each seed passes the targets' checks as it is.
        svrl_core_fuzz::check_file(file, &obs);
        let rebuild = if file[4] == 1 { 0xc000 } else { 0x8000 };
        for (flag, part) in [(0u16, &file[..]), (rebuild, &file[16..])] {
            let mut input = (part.len() as u16 | flag).to_le_bytes().to_vec();
            input.extend_from_slice(part);
            input.push(4);
            input.extend_from_slice(&obs);
            fs::write(format!("corpus/model_load/seed{i}_{flag:x}"), input)?;
        }
        let mut input = vec![i as u8, 0xff, 0, 0, 0, 4];
        input.extend_from_slice(&obs);
        fs::write(format!("corpus/model_mutate/seed{i}"), input)?;
    }
    Ok(())
}
