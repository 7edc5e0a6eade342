"""Contact-network statistics: the network that carries P(f).

Every function takes a canonical contact dataset (all its snapshots) and
returns xarray objects with units and long names; the dimension (2D or 3D) and
the axes come from the data (:func:`~granstat.network.contacts.spatial_axes`,
:func:`~granstat.network.contacts.axes_and_reason`: a monolayer is 2D) or from
the attribute ``spatial_axes``.

* :func:`coordination` -- contacts per particle, rattlers (iterative, ``zmin``), Z, P(z);
* :func:`backbone` -- the contact dataset without the rattlers' contacts (``gs.fit`` of it: P(f) of the backbone);
* :func:`stress`, :func:`particle_stress`, :func:`principal_stresses` -- the Love-Weber stress;
* :func:`volume_choice`, :func:`pack_bounds`, :func:`particle_volumes` -- the volume it divides by (the
  pack's by default) and Laguerre cells;
* :func:`fabric`, :func:`anisotropy` -- fabric tensors, anisotropies, the stress-force-fabric check;
* :func:`strong_weak` -- Radjai's strong and weak networks;
* :func:`orientation` -- contact and force roses (``granstat.plot.rose`` draws them);
* :func:`mobilization` -- friction mobilization f_t / (mu f_n);
* :func:`small_force_exponent` -- theta of P(f) ~ f^theta, binning-free, with its error;
* :func:`walls` -- what each wall carries;
* :func:`summary` -- every per-snapshot scalar in one Dataset;
* :func:`force_chains`, :func:`percolation` -- Peters' force chains, clusters of strong contacts;
* :func:`fields`, :func:`depth_profile` -- coarse-grained density and stress (Gaussian or Lucy kernel,
  mirrored or truncated at the walls);
* :func:`wall_profile`, :func:`janssen`, :func:`janssen_fit`, :func:`wall_force_distribution` -- the walls;
* :func:`force_correlation` -- spatial correlation of forces and particle stresses, correlation length;

Their figures are in :mod:`granstat.plot` (``gs.plot.plot_chains``, ``plot_chain_lengths``,
``plot_stress_field``, ``plot_depth_profile``, ``plot_janssen``, ``force_network``, ``rose``): the
network never imports the plotting layer.

The sign conventions are those of LAMMPS's pair virial: compression positive.

Grains only by default: on a dataset whose ``particle_role`` names particles
that are not grains (a piston made of spheres), every function above that
takes a dataset takes the grains alone (``grains_only=True``), counts the
body's contacts with grains as wall contacts (the piston's as the top wall's:
its load is measured from its contacts), warns, and puts
``left_out_particles`` on its result (:mod:`granstat.network._grains`).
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
from granstat.network.volume import pack_bounds, particle_volumes, volume_choice
from granstat.network.contacts import axes_and_reason, spatial_axes
from granstat.network.chains import force_chains, percolation
from granstat.network.correlations import correlation_length, force_correlation
from granstat.network.fields import KERNELS, depth_profile, fields
from granstat.network.janssen import janssen, janssen_fit, janssen_stress, wall_force_distribution, wall_profile
from granstat.network._grains import takes_grains

# grains only by default: every function of a pack takes the grains alone and says what it left out
(backbone, coordination, rattler_mask, stress, particle_stress, fabric, anisotropy, strong_weak, orientation,
 mobilization, small_force_exponent, walls, summary, force_chains, percolation, fields, depth_profile, wall_profile,
 janssen, wall_force_distribution, force_correlation, pack_bounds, particle_volumes,
 volume_choice) = map(takes_grains, (
    backbone, coordination, rattler_mask, stress, particle_stress, fabric, anisotropy, strong_weak, orientation,
    mobilization, small_force_exponent, walls, summary, force_chains, percolation, fields, depth_profile, wall_profile,
    janssen, wall_force_distribution, force_correlation, pack_bounds, particle_volumes, volume_choice))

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
    "axes_and_reason",
    "pack_bounds",
    "particle_volumes",
    "volume_choice",
    "stress",
    "strong_weak",
    "summary",
    "walls",
]
