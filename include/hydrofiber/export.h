/* Symbol visibility for the hydrofiber public API. */
#ifndef HYDROFIBER_EXPORT_H
#define HYDROFIBER_EXPORT_H

#if defined(_WIN32) && !defined(HF_STATIC_DEFINE)
#  ifdef HF_BUILDING_LIBRARY
#    define HF_API __declspec(dllexport)
#  else
#    define HF_API __declspec(dllimport)
#  endif
#elif defined(__GNUC__) || defined(__clang__)
#  define HF_API __attribute__((visibility("default")))
#else
#  define HF_API
#endif

#endif
