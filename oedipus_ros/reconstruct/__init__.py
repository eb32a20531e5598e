"""The flight reconstruction: one joint study of every uncertain input of the coupled flight (no rclpy).

:mod:`.study` reads a study file (``config/studies/*.yaml``: each input's range and reasoning) and
draws the quasi-random design; :mod:`.calibration` fits each case's brake and shut-off on the cheap
point-mass model and checks it on the full run; :mod:`.facts` measures the paper's flight facts
F0..F7 on a run and scores them; :mod:`.energy_split` splits each attachment's energy flow;
:mod:`.case` is the runner one case executes in a worker (screening on the massless line, or the
converged re-run); :mod:`.results` turns the results tables into the report's data. The sweep
package's table, lock, resume and engines run the cases; ``oedipus-reconstruct`` is the command and
:mod:`oedipus_ros.reports.reconstruction` renders docs/RECONSTRUCTION.md.
"""
