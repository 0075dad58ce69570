"""The planar four-link ski jumper (Hubbard, Hibbard, Yeadon & Komor 1989): the model, its
setup from a problem, the OCP statements, guesses, tasks, result tables, figures and its part
in sweeps. Imports the engine, the environment and the schema; never the skier or the app."""
