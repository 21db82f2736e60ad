"""Finite element matrices and their assembly."""
from .assembly import Assembly, assemble, element_matrices
from .elements import ElementMatrices, coupling_element, disk_node, shaft_element

