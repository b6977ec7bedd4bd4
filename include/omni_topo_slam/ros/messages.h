/**
 * @file messages.h
 * @brief The package's generated messages and services, included in one place.
 *
 * The generated C++ types live in namespace `omni_topo_slam` (the package name), which is also
 * the core's namespace, and three names exist in both: the core's `TopologicalMap` (class),
 * `Place` and `RankedPlace` (structs) and the messages of the same names. While the generated
 * headers are read, their short typedefs are renamed `TopologicalMapMsg`, `PlaceMsg` and
 * `RankedPlaceMsg`; the message templates (`TopologicalMap_` ...), the `...Ptr` typedefs, the
 * data-type strings on the wire ("omni_topo_slam/TopologicalMap") and the message definitions
 * are untouched. The ROS layer includes the generated headers only through this file.
 */
#pragma once

// Everything the generated headers include from other packages first, so that the renaming
// below only touches this package's headers.
#include <geometry_msgs/Pose.h>
#include <ros/message_operations.h>
#include <ros/serialization.h>
#include <ros/service_traits.h>
#include <ros/types.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Header.h>

#define TopologicalMap TopologicalMapMsg
#define Place PlaceMsg
#define RankedPlace RankedPlaceMsg
#include <omni_topo_slam/GetCurrentPlace.h>
#include <omni_topo_slam/GetMap.h>
#include <omni_topo_slam/GetPlaceImage.h>
#include <omni_topo_slam/GetRoute.h>
#include <omni_topo_slam/LoadMap.h>
#include <omni_topo_slam/Place.h>
#include <omni_topo_slam/PlaceEdge.h>
#include <omni_topo_slam/PlaceEvent.h>
#include <omni_topo_slam/QueryPlace.h>
#include <omni_topo_slam/RankedPlace.h>
#include <omni_topo_slam/RouteStep.h>
#include <omni_topo_slam/SaveMap.h>
#include <omni_topo_slam/SetLabel.h>
#include <omni_topo_slam/SetMode.h>
#include <omni_topo_slam/TopologicalMap.h>
#undef TopologicalMap
#undef Place
#undef RankedPlace
