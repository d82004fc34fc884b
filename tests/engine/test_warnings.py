"""fmi2Warning is counted per component by both coupling schemes; an error still stops."""

import math

import pytest

from passive_arm.engine.coupling import SCHEMES, ComponentPlan, read_outputs, set_inputs
from passive_arm.engine.fmi import FmuFailure


def _plan(name, set_status=0, step_status=0, get_status=0, outputs=(1.0,)):
    """A plan whose FMI calls are Python functions returning the given statuses."""
    out_view = memoryview(bytearray(8 * len(outputs))).cast("d")
    for i, value in enumerate(outputs):
        out_view[i] = value
    return ComponentPlan(
        name=name, component=None,
        set_real=lambda *_: set_status, in_refs=0, n_in=1, in_values=0, gathers=(),
        do_step=lambda *_: step_status, step=0.1,
        get_real=lambda *_: get_status, out_refs=0, n_out=len(outputs), out_values=0,
        out_view=out_view, warnings=[0])


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_each_warning_is_counted_against_its_component(scheme):
    quiet, noisy, chatty = _plan("quiet"), _plan("noisy", step_status=1), _plan(
        "chatty", set_status=1, step_status=1, get_status=1)
    for k in range(5):
        SCHEMES[scheme]([quiet, noisy, chatty], 0.1 * k)
    assert (quiet.warnings, noisy.warnings, chatty.warnings) == ([0], [5], [15])


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
@pytest.mark.parametrize("status", [2, 3, 4])
def test_discard_error_and_fatal_stop_the_step(scheme, status):
    with pytest.raises(FmuFailure) as failure:
        SCHEMES[scheme]([_plan("ok"), _plan("bad", step_status=status)], 0.3)
    assert (failure.value.component, failure.value.call, failure.value.status) == (
        "bad", "fmi2DoStep", status)
    assert failure.value.time == 0.3


def test_initialisation_reads_and_sets_count_warnings_and_refuse_nan():
    plan = _plan("p", set_status=1, get_status=1)
    read_outputs(plan, 0.0)
    set_inputs(plan, 0.0)
    assert plan.warnings == [2]
    with pytest.raises(FmuFailure) as failure:
        read_outputs(_plan("nan", outputs=(1.0, math.nan)), 0.0)
    assert failure.value.nonfinite
