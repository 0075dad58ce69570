"""The three-body 3-D skate skier DAE: the model, force-binding data, its setup from a
problem, the push-profile OCP, the steady skating cycle and its V2 form with poles (``poles.py``,
``v2.py``), tasks, result tables, figures and its part in sweeps. Imports the engine, the
mechanics, the environment and the schema; never the jumper or the app."""
