/* version.h: the hypoload version string. */
#ifndef HYPOLOAD_VERSION_H
#define HYPOLOAD_VERSION_H
#define HYPOLOAD_VERSION "0.1.0"
#endif
