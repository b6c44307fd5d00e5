# %% [markdown]
# # A rerun recording
# A flight saved as a rerun recording (.rrd), written to a file and read back; no viewer is started.
# Open it later with `mjflap view FILE.rrd` (or `rerun FILE.rrd`) on a machine with a display.

# %%
import os

from _common import SMALL, work_dir

import mjflap

# %%
folder = work_dir("rerun_recording")
os.makedirs(folder)
path = os.path.join(folder, "nominal.rrd")
result = mjflap.run(mjflap.KinematicParams(), config=mjflap.RunConfig(cycles=2 if SMALL else 10))
mjflap.record(result, path)          # what `mjflap run --rerun FILE.rrd` writes; checked whole before the rename
print(f"{path}: {os.path.getsize(path) / 1e6:.1f} MB")

# %% Read it back with rerun's own reader (what mjflap does before it gives the file its name).
from rerun.chunk import RrdReader  # noqa: E402

for entry in RrdReader(path).recordings():
    print("recording", entry.recording_id, "of application", entry.application_id)
# Its entity paths (the world frame, the time series, the averaged beat) are listed in mjflap/present/recording.py.
