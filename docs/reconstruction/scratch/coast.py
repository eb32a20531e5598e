# Simple coast model: relative motion of two masses, line massless, T = T0 * r_s / r(l) (massless spool),
# no gravity gradient. Finds v_s, T0 so that the spool stops at 958 m after a coast of D seconds.
import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq
mu = 131*84/215.0
def radius(l, rc, K, Ltot):  # K = d^2/(pi w)
    return np.sqrt(rc**2 + (Ltot - l)*K)
def solve(D, ls, rc, K, Ltot=1200.0, lend=958.0):
    rs = radius(ls, rc, K, Ltot)
    # work per unit T0 from ls to l
    def W(l): return quad(lambda s: rs/radius(s, rc, K, Ltot), ls, l)[0]
    Wend = W(lend)
    def duration(T0):
        vs2 = 2*T0*Wend/mu
        f = lambda l: 1.0/np.sqrt(max(vs2 - 2*T0*W(l)/mu, 1e-300))
        # integrable singularity at lend: substitute near the end analytically
        Tend = T0*rs/radius(lend, rc, K, Ltot)
        eps = 0.5
        a = quad(f, ls, lend-eps, limit=200)[0]
        b = 2*np.sqrt(2*eps*mu/Tend)/2*1.0  # sqrt(2 eps mu / Tend)*... t = sqrt(2 eps/a_end)
        b = np.sqrt(2*eps*mu/Tend)
        return a + b
    T0 = brentq(lambda T: duration(T) - D, 0.05, 20)
    vs = np.sqrt(2*T0*Wend/mu)
    return T0, T0*rs/radius(lend, rc, K, Ltot), vs
d = 0.95e-3
for (rc, w, Ltot) in [(0.03,0.08,1200),(0.015,0.08,1200),(0.02,0.04,1200),(0.03,0.08,1150),(0.03,0.03,1200),(0.0,0.08,1200)]:
    K = d*d/(np.pi*w)
    x = rc**2/K
    print(f"rc={rc} w={w} Ltot={Ltot} x={x:.0f} m  r_s/r_e(ls=60)={radius(60,rc,K,Ltot)/radius(958,rc,K,Ltot):.3f}")
    for S in (121, 150, 180, 200, 223):
        tth = 15.0
        # iterate ls from v_s: ls = tth*(1+vs)/2
        ls = 50.0
        for _ in range(5):
            T0, T1, vs = solve(448 - S - tth, ls, rc, K, Ltot)
            ls = tth*(1+vs)/2
        F = 84*(vs-1)/tth
        print(f"   S={S}: T {T0:.2f} -> {T1:.2f} N, v_s={vs:.2f} m/s, l_s={ls:.0f} m, thrust~{F:.0f} N (15 s)")
