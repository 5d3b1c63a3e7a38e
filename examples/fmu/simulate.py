# The closed-loop FMU in FMPy: the shipped upshift, gear 2 requested at 0.5 s.
import numpy as np
from fmpy import simulate_fmu

# Inputs: constant 10 kN m demand, 10 % grade; target gear 0 (no request), then 2. The
# request steps half a controller period before 0.5 s, so the sample at 0.5 s reads it.
inputs = np.array(
    [(0.0, 10000.0, 0, 10.0), (0.4995, 10000.0, 0, 10.0),
     (0.4995, 10000.0, 2, 10.0), (3.0, 10000.0, 2, 10.0)],
    dtype=[("time", float), ("drive_torque_demand_nm", float),
           ("target_gear", np.int32), ("grade_percent", float)],
)
result = simulate_fmu(
    # output_interval is FMPy's communication step for co-simulation: one controller period.
    "powershift.fmu", stop_time=3.0, output_interval=0.001, input=inputs,
    output=["gear", "phase", "vehicle_speed_m_s", "drive_torque_nm", "friction_energy_j"],
)
end = result[-1]
print(f"t = {end['time']:.3f} s: gear {end['gear']}, {end['vehicle_speed_m_s']:.3f} m/s, "
      f"drive torque {end['drive_torque_nm']:.0f} N m, clutch heat {end['friction_energy_j']:.0f} J")
assert end["gear"] == 2, "the upshift did not finish"
