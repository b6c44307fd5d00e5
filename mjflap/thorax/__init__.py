"""The insect-thorax model of Sec. II.B-C: its parameters, its rig (the lab's step loop on
models/thorax) and its passive periodic steady state, whose fitted flap shape feeds the flapper.

``mjflap.thorax`` is also the API's verb (``mjflap.thorax(params)``, ``simulate_thorax``): Python
binds a subpackage's name on its parent once the subpackage is imported, so this package is itself
callable and calls the verb, whichever of the two ``mjflap.thorax`` names.
"""
import sys
import types


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        from mjflap.thorax.steady_state import simulate_thorax
        return simulate_thorax(*args, **kwargs)

    @property
    def __wrapped__(self):
        # what inspect.signature and help() show for mjflap.thorax: the verb's own signature
        from mjflap.thorax.steady_state import simulate_thorax
        return simulate_thorax


sys.modules[__name__].__class__ = _CallableModule
