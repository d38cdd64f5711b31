# Sourced by the scripts and tests that compare the trainer's Pendulum with
# Gymnasium's: PyPI gymnasium (1.x) and numpy in a virtual environment
# outside the clone (made by bringup/setup.sh --gym).
GYMNASIUM_VERSION=1.2.3
GYM_NUMPY_VERSION=2.2.6
UAVREG_GYM_VENV=${UAVREG_GYM_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/uavreg/gymnasium-$GYMNASIUM_VERSION}
export UAVREG_GYM_PYTHON=$UAVREG_GYM_VENV/bin/python
