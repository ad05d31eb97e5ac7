// The particle phase from the bridge: eps_s, Us, Kd, and from them eps_f and
// the solid flux
bridge->cellFields(U, epss, Us, Kd);
epsf = 1 - epss;
phiS = fvc::flux(Us);
