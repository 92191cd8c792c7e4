"""The public API in one pass, as a notebook would use it (docs/api.md): both models, an
effect, a sweep into a database, a surrogate trained on it, and a diagnosis. Writes db/,
ckpt/, meas/ and diag/ under the current folder; about 50 s on two cores."""

import numpy as np
import trunklab

# The human trunk of subject P1, calibrated to seed 000's Table 2, pushed at T8.
trunk = trunklab.HumanTrunk(trunklab.subject_anthropometry("P1"), trunklab.calibrated_parameters("P1"))
t = np.arange(4000) / 2000.0
push = 100.0 * np.clip((t - 0.1) / 0.025, 0.0, 1.0)            # a 100 N step, 25 ms rise
linear = trunk.simulate(push, dt_s=1 / 2000.0)
softer = trunklab.HumanTrunk(trunk.anthropometry, trunk.params,
                             effects=(trunklab.make_effect("stiffness_softening", 0.3),))
print(f"peak T8 displacement: {linear.t8_displacement_m.max() * 1e3:.2f} mm linear, "
      f"{softer.simulate(push, dt_s=1 / 2000.0).t8_displacement_m.max() * 1e3:.2f} mm softened")

# The elephant trunk's rod model, its tip softened by a gradient.
elephant = trunklab.ElephantTrunk(effects=(trunklab.make_effect("stiffness_gradient", 0.5),))
print(f"elephant: {elephant.n_nodes} nodes, {elephant.total_mass_kg:.1f} kg, {elephant.length_m:.2f} m")

# A sweep into a Parquet database, opened again.
from importlib.resources import files
db = trunklab.run_sweep(files("trunklab.sweeps") / "quickstart.toml", "db/p1", progress=False)
info = trunklab.open_dataset(db)
print(f"database: {info.n_rows} rows, schema {info.metadata['schema_version']}")

# A surrogate trained on it, loaded back.
trunklab.train_surrogate(db, "human-forward", "ckpt/hf", epochs=20, progress=False)
surrogate = trunklab.load_surrogate("ckpt/hf")
rows = trunklab.read_table(db).to_pandas().head(3)
inputs = {b.column: rows[b.column].to_numpy(dtype=float) for b in surrogate.spec.inputs}
predicted = surrogate.predict(inputs)                            # SI, the database's units
print(f"surrogate: d0 {np.round(predicted['d0_mm'], 2)} mm against {np.round(rows['d0_mm'].to_numpy(), 2)}")

# Measurements with a hidden effect, and the diagnosis that finds it.
trunklab.synthesize("human", "quadratic_damping=300", "1", 1, "meas/p1.csv")
report = trunklab.diagnose("human", "meas/p1.csv", "diag/p1", progress=False, recording=False)
print(f"missing effect: {report['missing_effect']}")
