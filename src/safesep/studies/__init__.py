"""What is computed from a mission, by concept, bottom first: ``acceptance`` (the verdict, the
safety case, the acceptance rule as chance constraints, per-sample evidence); at this level the
study made once and the paper's runs (``study``, ``pipeline``); ``envelopes`` (the solar
envelope, the truth-model p band, the solar scenarios, the safety horizon); ``risk`` (rare
events, the collision probability, conjunction-grade Pc); ``failures`` (failure modes,
recontact, the third maneuver, recovery); ``design`` (the design search).

Layer of docs/architecture.md: its modules import only this package and the ones below it, and
each sub-package only itself, the ones before it in the list above and the layers below.
"""
