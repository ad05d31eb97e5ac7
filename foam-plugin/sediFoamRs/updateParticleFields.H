// The particle phase from the bridge: eps_s, Us, the implicit drag Kd and Ud,
// and from them eps_f and the solid flux
bridge->cellFields(U, epss, Us, Kd, Ud);
epsf = 1 - epss;
phiS = fvc::flux(Us);
// No grain crosses the domain's boundaries (walls, inlets, outlets): the
// solid flux there is zero, whatever the averaged Us next to them
forAll(phiS.boundaryField(), patchi)
{
    if (!phiS.boundaryField()[patchi].coupled())
    {
        phiS.boundaryFieldRef()[patchi] = 0;
    }
}
