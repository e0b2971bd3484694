"""Linear aeroelastic models: modal structure + linear UVLM, flutter, frequency responses, gust spectra.

Modules
-------
modal
    Modal basis of free or clamped structures by symmetry (3.2).
system
    :class:`AeroelasticModel`: the sparse descriptor system in ``[eta, eta', Gamma_W]``.
flutter
    Eigenvalues versus airspeed, mode tracking, flutter and divergence speeds; rigid-body
    (free-free) roots of the free-flying aircraft.
rigid
    Short-period approximation from steady-VLM stability derivatives (check of the rigid roots).
response
    Frequency responses of named inputs (gusts, controls, modal forces) to named outputs.
spectrum
    Von Karman continuous turbulence: A-bar and N0 (CS-25.341(b)).
"""
