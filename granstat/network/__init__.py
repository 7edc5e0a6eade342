"""Contact-network statistics: the network that carries P(f).

Every function takes a canonical contact dataset (all its snapshots) and
returns xarray objects with units and long names; the dimension (2D or 3D) and
the axes come from the data (:func:`~granstat.network.contacts.spatial_axes`).

* :func:`coordination` -- contacts per particle, rattlers (iterative, ``zmin``), Z, P(z);
* :func:`backbone` -- the contact dataset without the rattlers' contacts (``gs.fit`` of it: P(f) of the backbone);
* :func:`stress`, :func:`particle_stress`, :func:`principal_stresses` -- the Love-Weber stress;
* :func:`fabric`, :func:`anisotropy` -- fabric tensors, anisotropies, the stress-force-fabric check;
* :func:`strong_weak` -- Radjai's strong and weak networks;
* :func:`orientation` -- contact and force roses (``granstat.plot.rose`` draws them);
* :func:`mobilization` -- friction mobilization f_t / (mu f_n);
* :func:`small_force_exponent` -- theta of P(f) ~ f^theta, binning-free, with its error;
* :func:`walls` -- what each wall carries;
* :func:`summary` -- every per-snapshot scalar in one Dataset;
* :func:`force_chains`, :func:`percolation` -- Peters' force chains, clusters of strong contacts;
* :func:`fields`, :func:`depth_profile` -- coarse-grained density and stress (Gaussian or Lucy kernel);
* :func:`wall_profile`, :func:`janssen`, :func:`janssen_fit`, :func:`wall_force_distribution` -- the walls;
* :func:`force_correlation` -- spatial correlation of forces and particle stresses, correlation length;

Their figures are in :mod:`granstat.plot` (``gs.plot.plot_chains``, ``plot_chain_lengths``,
``plot_stress_field``, ``plot_depth_profile``, ``plot_janssen``, ``force_network``, ``rose``): the
network never imports the plotting layer.

The sign conventions are those of LAMMPS's pair virial: compression positive.
"""

from granstat.network.coordination import backbone, coordination, find_rattlers, rattler_mask
from granstat.network.exponent import power_law_exponent, small_force_exponent
from granstat.network.fabric import FABRIC_KINDS, anisotropy, fabric
from granstat.network.friction import mobilization
from granstat.network.orientation import orientation
from granstat.network.stress import particle_stress, principal_stresses, stress
from granstat.network.subnetworks import strong_weak
from granstat.network.summary import SUMMARY_VARIABLES, summary
from granstat.network.walls import walls
from granstat.network.contacts import spatial_axes
from granstat.network.chains import force_chains, percolation
from granstat.network.correlations import correlation_length, force_correlation
from granstat.network.fields import KERNELS, depth_profile, fields
from granstat.network.janssen import janssen, janssen_fit, janssen_stress, wall_force_distribution, wall_profile

__all__ = [
    "FABRIC_KINDS",
    "KERNELS",
    "correlation_length",
    "depth_profile",
    "fields",
    "force_chains",
    "force_correlation",
    "janssen",
    "janssen_fit",
    "janssen_stress",
    "percolation",
    "wall_force_distribution",
    "wall_profile",
    "SUMMARY_VARIABLES",
    "anisotropy",
    "backbone",
    "coordination",
    "fabric",
    "find_rattlers",
    "mobilization",
    "orientation",
    "particle_stress",
    "power_law_exponent",
    "principal_stresses",
    "rattler_mask",
    "small_force_exponent",
    "spatial_axes",
    "stress",
    "strong_weak",
    "summary",
    "walls",
]
