# Sourced by the scripts that build with `--features train`: points torch-sys
# at the project's PyTorch virtual environment (made by bringup/setup.sh).
TORCH_VERSION=2.13.0
UAVREG_TORCH_VENV=${UAVREG_TORCH_VENV:-${XDG_CACHE_HOME:-$HOME/.cache}/uavreg/torch-$TORCH_VERSION}
export VIRTUAL_ENV=$UAVREG_TORCH_VENV
export PATH=$UAVREG_TORCH_VENV/bin:$PATH
export LIBTORCH_USE_PYTORCH=1
