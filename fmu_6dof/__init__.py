"""The 6-DOF truth plant (``AUV6DOF.fmu``): Fossen's vector form with Prestero's REMUS 100 coefficients.

docs/EQUATIONS.md section 17.  The pure modules (:mod:`.params`, :mod:`.model`, :mod:`.dynamics`,
:mod:`.ports`, :mod:`.vehicle`) import only the standard library and :mod:`auvcore`; the build
bundles them with the core into ``AUV6DOF.fmu`` (kind ``"plant6dof"``).
"""
from .params import SixDofParams

__all__ = ["SixDofParams"]
