# Coast phase with spool inertia: T = (tau_b/r + J v^2 K/(2 r^4)) / (1 + J/(mu r^2)), mu dv/dt = -T (+ tidal),
# r^2 = rc^2 + (Ltot - l) K, K = d^2/(pi w). Brake torque found so that v = 0 exactly at l = 958 m;
# the coast start (l_s, v_s) then follows from the coast duration D. Tidal pull k l (3cos^2 a - 1) mu, k = 1.2e-6/s^2.
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
mu = 131*84/215.0; d = 0.95e-3; k = 1.2e-6; gg = 3*np.cos(np.radians(12))**2 - 1
def run(rc, w, Lt, J, D, tidal=True):
    K = d*d/(np.pi*w)
    r = lambda l: np.sqrt(rc**2 + (Lt - l)*K)
    def tension(l, v, tb):
        return (tb/r(l) + J*v*v*K/(2*r(l)**4))/(1 + J/(mu*r(l)**2))
    # integrate backwards from the stop (l=958, v=0) for D seconds, given tb
    def back(tb):
        def f(t, y):
            l, v = y
            return [-v, (tension(l, v, tb) - (mu*k*l*gg if tidal else 0.0))/mu]   # reversed time
        s = solve_ivp(f, (0, D), [958.0, 0.0], rtol=1e-9, atol=1e-9, dense_output=True)
        return s
    # choose tb so that the back-integration reaches l_s consistent with a 15 s thrust from 1 m/s: l_s = 7.5 (1 + v_s)
    def resid(tb):
        s = back(tb); l, v = s.y[:, -1]
        return l - 7.5*(1 + v)
    tb = brentq(resid, 1e-3, 1.0)
    s = back(tb); l_s, v_s = s.y[:, -1]
    T_start = tension(l_s, v_s, tb); T_end = tension(958.0, 0.0, tb)
    return tb, l_s, v_s, T_start, T_end
print("rc[m] w[m] Ltot[m] J[kg m2]  x[m] | S=150: T0->T1 ratio | S=180 | S=200 | r_s/r_e")
for rc, w, Lt, J in [(0.03,0.08,1200,0.008),(0.03,0.08,1200,0.003),(0.03,0.08,1200,0.0),
                     (0.015,0.08,1200,0.008),(0.015,0.08,1200,0.003),(0.02,0.04,1200,0.003),
                     (0.03,0.03,1200,0.003),(0.01,0.02,1200,0.003),(0.03,0.08,1150,0.003),(0.015,0.08,1150,0.003),
                     (0.015,0.08,1250,0.003)]:
    K = d*d/(np.pi*w); x = rc*rc/K
    out = []
    for S in (150, 180, 200):
        tb, ls, vs, T0, T1 = run(rc, w, Lt, J, 448 - S - 15)
        out.append(f"{T0:.2f}->{T1:.2f} ({T1/T0:.2f})")
    rs = np.sqrt(rc**2+(Lt-55)*K); re = np.sqrt(rc**2+(Lt-958)*K)
    print(f"{rc:.3f} {w:.2f} {Lt:5.0f} {J:.3f} {x:6.0f} | " + " | ".join(out) + f" | {rs/re:.2f}  r_full={np.sqrt(rc**2+Lt*K):.3f} m")
