# The rosdep keys package.xml names, copied verbatim from rosdep's own list:
# github.com/ros/rosdistro, rosdep/python.yaml at commit 8468e88ccd523427f9131e39d2af0938f1c298b2
# (2026-08-22). test/test_package.py checks every python3-* key of package.xml against it.
# To refresh: copy each key's block from a newer rosdep/python.yaml and update the commit.
python3-hypothesis:
  debian: [python3-hypothesis]
  fedora: [python3-hypothesis]
  gentoo: [dev-python/hypothesis]
  ubuntu: [python3-hypothesis]
python3-lxml:
  alpine: [py3-lxml]
  arch: [python-lxml]
  debian: [python3-lxml]
  fedora: [python3-lxml]
  freebsd: [devel/py-lxml]
  gentoo: [dev-python/lxml]
  nixos: [python3Packages.lxml]
  openembedded: [python3-lxml@openembedded-core]
  opensuse: [python3-lxml]
  osx:
    pip:
      packages: [lxml]
  rhel: ['python%{python3_pkgversion}-lxml']
  ubuntu: [python3-lxml]
python3-matplotlib:
  alpine: [py3-matplotlib]
  arch: [python-matplotlib]
  debian: [python3-matplotlib]
  fedora: [python3-matplotlib]
  freebsd: [math/py-matplotlib]
  gentoo: [dev-python/matplotlib]
  nixos: [python3Packages.matplotlib]
  openembedded: [python3-matplotlib@meta-python]
  opensuse: [python3-matplotlib]
  osx:
    pip:
      depends: [pkg-config, freetype, libpng12-dev]
      packages: [matplotlib]
  rhel:
    '*': ['python%{python3_pkgversion}-matplotlib']
    '7': null
  slackware: [python3-matplotlib]
  ubuntu: [python3-matplotlib]
python3-numba:
  debian: [python3-numba]
  ubuntu: [python3-numba]
python3-numpy:
  alpine: [py3-numpy]
  arch: [python-numpy]
  debian: [python3-numpy]
  fedora: [python3-numpy]
  freebsd: [math/py-numpy]
  gentoo: [dev-python/numpy]
  nixos: [python3Packages.numpy]
  openembedded: [python3-numpy@openembedded-core]
  opensuse: [python3-numpy]
  rhel: ['python%{python3_pkgversion}-numpy']
  ubuntu: [python3-numpy]
python3-pytest:
  alpine: [py3-pytest]
  arch: [python-pytest]
  debian: [python3-pytest]
  fedora: [python3-pytest]
  freebsd: [devel/py-pytest]
  gentoo: [dev-python/pytest]
  nixos: [python3Packages.pytest]
  openembedded: [python3-pytest@openembedded-core]
  opensuse: [python3-pytest]
  osx:
    pip:
      packages: [pytest]
  rhel: ['python%{python3_pkgversion}-pytest']
  ubuntu: [python3-pytest]
python3-trimesh-pip:
  debian:
    pip:
      packages: [trimesh]
  fedora:
    pip:
      packages: [trimesh]
  ubuntu:
    pip:
      packages: [trimesh]
python3-yaml:
  alpine: [py3-yaml]
  arch: [python-yaml]
  debian: [python3-yaml]
  fedora: [python3-PyYAML]
  freebsd: [devel/py-pyyaml]
  gentoo: [dev-python/pyyaml]
  nixos: [python3Packages.pyyaml]
  openembedded: [python3-pyyaml@openembedded-core]
  opensuse: [python3-PyYAML]
  osx:
    pip:
      packages: [pyyaml]
  rhel: ['python%{python3_pkgversion}-yaml']
  ubuntu: [python3-yaml]
python3-yourdfpy-pip:
  '*':
    pip:
      packages: [yourdfpy]
