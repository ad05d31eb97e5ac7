// The particle phase from the bridge: eps_s, Us, the implicit drag Kd and Ud,
// and from them eps_f and the solid flux
bridge->cellFields(U, epss, Us, Kd, Ud);
epsf = 1 - epss;
phiS = fvc::flux(Us);
// No grain crosses a wall: the solid flux there is zero, whatever the
// averaged Us next to it (the mixture would leak through the wall otherwise)
forAll(phiS.boundaryField(), patchi)
{
    if (isA<wallFvPatch>(mesh.boundary()[patchi]))
    {
        phiS.boundaryFieldRef()[patchi] = 0;
    }
}
