# Sourced by the device scripts (gpu-check.sh, gpu-bench.sh, gpu-mirrors.sh) from the repository
# root: unpacks the Vulkan loader, glvnd and the validation layers carried in .gl, links this
# checkout where the test binaries were built (/work/main), copies .dev/reflector to target/$1/
# and points the loader at the NVIDIA driver where it does not find it by itself.
for f in .gl/*.deb; do dpkg -x "$f" /; done
ldconfig
mkdir -p /work "target/$1" target/tmp
[ -e /work/main ] || ln -s "$PWD" /work/main
cp .dev/reflector "target/$1/"
export RUST_LOG=warn
if ! .dev/reflector info >/dev/null 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  export __EGL_VENDOR_LIBRARY_FILENAMES=/usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json
fi
