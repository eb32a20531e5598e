# How many parallel Zener (Maxwell arms + equilibrium spring) elements keep eta within +-10 % of a target
# over 0.05..50 rad/s? Relaxation rates log-spaced, weights by nonlinear least squares on log(eta).
import numpy as np
from scipy.optimize import least_squares
w = np.logspace(np.log10(0.05), np.log10(50), 400)
def eta_of(p, rates):
    g = np.exp(p)            # arm moduli relative to the equilibrium modulus
    s = 1j*w[:,None]/rates[None,:]
    E = 1 + (g[None,:]*s/(1+s)).sum(1)
    return E.imag/E.real, E
for target in (0.01, 0.1, 0.3):
    for n in (2,3,4,5,6):
        best=None
        for pad in (0.0, 0.3, 0.6):
            rates = np.logspace(np.log10(0.05)-pad, np.log10(50)+pad, n)
            r = least_squares(lambda p: np.log(eta_of(p,rates)[0]/target), np.full(n, np.log(target)))
            e,E = eta_of(r.x, rates)
            dev = np.max(np.abs(e/target-1))
            if best is None or dev<best[0]: best=(dev, pad, rates, r.x, E)
        dev,pad,rates,p,E = best
        print(f"eta={target}: n={n} max dev {dev*100:5.1f}%  pad {pad} decades  rates {np.round(rates,3)}  "
              f"E(50)/E(0.05)={abs(E[-1])/abs(E[0]):.3f}  sum g={np.exp(p).sum():.3f}")
