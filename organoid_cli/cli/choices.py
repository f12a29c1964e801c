"""The CLI's choice types: Enums of the allowed values, built from their sources (the spec's
Literals, the execution backends), so that --help lists them and Click refuses any other."""
from __future__ import annotations

import typing
from enum import Enum

from ..campaign.execute import BACKENDS
from ..campaign.plan import ORDERS
from ..campaign.summary import FORMATS
from ..model.spec import ModelParams, ProtocolParams


def choices(name: str, values) -> type[Enum]:
    """An Enum of the allowed values (their source: the spec's Literal, the backends), so
    that --help lists them and Click refuses any other."""
    return Enum(name, {str(v): str(v) for v in values}, type=str)


Backend = choices("Backend", BACKENDS)
Integrator = choices("Integrator", typing.get_args(ProtocolParams.model_fields["integrator"].annotation))
FaceCentre = choices("FaceCentre", typing.get_args(ModelParams.model_fields["face_centre"].annotation))
Order = choices("Order", ORDERS)
TableFormat = choices("TableFormat", FORMATS)
