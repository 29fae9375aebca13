"""Imported by the local pool's forkserver (``set_forkserver_preload``): warms it once,
so each worker it forks starts with the campaign's modules and libraries loaded."""
from .worker import warm_up

warm_up()
