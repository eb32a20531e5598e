import numpy as np
rho=2.9e-3; Om=2*np.pi*0.71; EA=2e4
for T in (2.0,1.0,0.13):
    c=np.sqrt(T/rho); lam=2*np.pi*c/Om; Z=np.sqrt(T*rho)
    print(f"T={T} N: c={c:.2f} m/s, lambda(spin)={lam:.2f} m, lambda/10={lam/10:.3f}, lambda/20={lam/20:.3f}, "
          f"beads(958 m) at l/10={958/(lam/10):.0f}, l/20={958/(lam/20):.0f}; Z={Z:.4f} kg/s; "
          f"P_circ(a=0.18)={Z*Om**2*0.18**2:.4f} W; chain cutoff 2c/h at h=23 m: {2*c/23:.2f} rad/s")
    k=Om/c
    for a in (0.18,0.12,0.06,0.004,0.002,0.001):
        print(f"     a={a}: ka={k*a:.4f}, (ka)^2/2={(k*a)**2/2:.2e}, static strain T/EA={T/EA:.1e}, ratio={(k*a)**2/2/(T/EA):.3g}, dT=EA(ka)^2/2={EA*(k*a)**2/2:.3g} N")
    q=EA*Om**2*0.18**2*rho/2
    print(f"     self-consistent Kirchhoff mean tension for a=0.18 with fixed ends: {(T+np.sqrt(T*T+4*q))/2:.2f} N")
for frac in (10,13,20):
    kh=2*np.pi/frac
    # continuum k, discrete omega error
    ratio=np.sin(kh/2)/(kh/2)
    # fixed omega: discrete wavenumber
    x=np.arcsin(kh/2); kd=2*x
    print(f"h=lambda/{frac}: omega_d/omega_c at same k = {ratio:.5f} ({(ratio-1)*100:+.2f}%); at same omega k_d/k={kd/kh:.5f} "
          f"({(kd/kh-1)*100:+.2f}%), phase speed {(kh/kd-1)*100:+.2f}%, group speed cos(k_d h/2)={np.cos(x):.4f} ({(np.cos(x)-1)*100:+.2f}%), "
          f"power flux ratio cos(k_d h/2) = {np.cos(x):.4f}")
# bead count limit for 1% standing wave at 2*Omega at tension T
for T in (1.0,0.13):
    c=np.sqrt(T/rho); lam2=2*np.pi*c/(2*Om)
    # sinc(x)=0.99 -> x
    from scipy.optimize import brentq
    x=brentq(lambda x: np.sin(x)/x-0.99,1e-6,1.0)
    h=2*x/(2*np.pi)*lam2
    print(f"T={T}: 1% standing-wave error at 2*Omega needs h <= {h:.3f} m = lambda(2 Omega)/{lam2/h:.1f}")
# spin energy and radiated energy
C=5.88; print("aft spin energy", 0.5*C*Om**2, "J; radiated at 1.4 N over 327 s:", np.sqrt(1.4*rho)*Om**2*0.18**2*327, "J")
